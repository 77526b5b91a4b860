"""Evaluation: every controller (a trained student, MPPI, the heuristic) played by one protocol on the same
held-out instances, with the paper's metrics.

- :mod:`rtw.evaluation.protocol`: episodes, their summary and the ``eval.json`` record.
- :mod:`rtw.evaluation.controllers`: the controller protocol, a policy as a controller, the heuristic.
- :mod:`rtw.evaluation.student`: a student's evaluation during and after training, and again later.
- :mod:`rtw.evaluation.policies`: shipped students (SB3 zips) and checkpoints as policies.
- :mod:`rtw.evaluation.baselines`: MPPI, the heuristic and the Table III proxy as jobs' results.
- :mod:`rtw.evaluation.proxy`: the Table III simulation proxy.
- :mod:`rtw.evaluation.term_shares`: each reward term's share of a rollout's return.
- :mod:`rtw.evaluation.video`: GIFs of rollouts (``rtw video``).
"""
