"""Training a student: :mod:`rtw.train.student` (its env and its PPO) and :mod:`rtw.train.loop` (the run:
the weight source, the callback that sets the weights every iteration, checkpoints, resume, extend)."""
