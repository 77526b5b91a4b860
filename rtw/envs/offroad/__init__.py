"""Off-road mobility on vertically challenging terrain (paper, section IV-B): a 1/10-scale car in PyBullet.

- :mod:`rtw.envs.offroad.env`: :class:`~rtw.envs.offroad.env.OffroadEnv` (the task, its reward terms
  and metrics) and its vector envs; :mod:`rtw.envs.offroad.config`: :class:`~rtw.envs.offroad.config.OffroadConfig`.
- :mod:`rtw.envs.offroad.terrain` and :mod:`rtw.envs.offroad.terrain_generation`: the heightfields.
- :mod:`rtw.envs.offroad.racecar`: the car's URDF, with a colliding body.
- :mod:`rtw.envs.offroad.view`: what a planner may see (:class:`~rtw.envs.offroad.view.OffroadPlannerView`);
  :mod:`rtw.envs.offroad.render`: a top-down map and a chase camera.
- :mod:`rtw.envs.offroad.vehicle_numpy` and :mod:`rtw.envs.offroad.vehicle_casadi`: the kinematic vehicle
  model MPPI plans with, in NumPy and in CasADi (they import nothing of the env).
"""
