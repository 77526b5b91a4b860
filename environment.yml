# conda users: conda env create -f environment.yml && conda activate rtw
# torch is pinned and comes from PyTorch's CPU wheel index when it is reachable (its 2.13.0+cpu sorts
# above PyPI's 2.13.0, a multi-GB CUDA build on Linux); offline, pip falls back to its configured
# indexes. Another build: replace the index line (e.g. .../whl/cu128), or delete it for PyPI's default.
name: rtw
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - --extra-index-url https://download.pytorch.org/whl/cpu
      - torch==2.13.0
      - -e .[dev,notebooks,mujoco]
