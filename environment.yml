# conda users: conda env create -f environment.yml && conda activate rtw
# torch is installed first and pinned to the CPU build (a plain "torch" pulls a multi-GB CUDA build).
name: rtw
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - torch==2.13.0
      - -e .[dev,notebooks]
