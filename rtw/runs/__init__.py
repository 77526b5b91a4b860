"""A training run on disk: its config (``config.json``), its files (written atomically), its resumable
checkpoint, and how it stops on a signal.

- :mod:`rtw.runs.config`: :class:`~rtw.runs.config.RunConfig` and the student's and evaluation's configs.
- :mod:`rtw.runs.files`: reading and writing run folders, provenance, the saved-config check.
- :mod:`rtw.runs.checkpoints`: ``checkpoint.pt``, written and restored.
- :mod:`rtw.runs.interrupt`: Ctrl-C and SIGTERM, which stop a run at its next iteration boundary.
"""
