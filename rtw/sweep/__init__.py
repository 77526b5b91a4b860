"""Sweeps: every task x method x seed of a profile, resumable, on one machine or on Ray.

- :mod:`rtw.sweep.profiles`: the TOML profiles and the jobs they list.
- :mod:`rtw.sweep.plan`: what a sweep will run, and the state of every job (``rtw status``).
- :mod:`rtw.sweep.runner`: running the plans in one pool; :mod:`rtw.sweep.backends`: local processes or Ray.
- :mod:`rtw.sweep.jobs`: one job, run to completion; :mod:`rtw.sweep.locks`: one process per run folder.
- :mod:`rtw.sweep.progress`: the runs in flight, shown and logged.
- :mod:`rtw.sweep.parking` and :mod:`rtw.sweep.collect`: unfinished runs carried to another machine, and
  finished ones into ``data/``.
"""
