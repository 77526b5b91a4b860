"""The method of the paper (section III): the reward terms, who sets their weights, and how the weights
reach a Stable-Baselines3 student.

- :mod:`rtw.method.rewards`: :class:`~rtw.method.rewards.RewardSpec`, a task's primary and auxiliary terms.
- :mod:`rtw.method.weights`: the weight sources (ER fixed, RR random, a schedule, the teacher's protocol).
- :mod:`rtw.method.teacher` and :mod:`rtw.method.teacher_config`: the RTW teacher (Algorithm 1) and its
  hyperparameters (Table I, "Teacher").
- :mod:`rtw.method.shaping`: :class:`~rtw.method.shaping.RewardWeighting`, the ``VecEnv`` wrapper that pays
  ``R = R_primary + sum_k w_k R_aux,k``.
- :mod:`rtw.method.ppo`: the PPO both agents are built with.
"""
