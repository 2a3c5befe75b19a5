"""Robot models: builders of the simulated robots (MjSpec) and their :class:`~wbc_bench.wbc.robot_spec.RobotSpec`.

``toro_like``: the TORO-like humanoid (the thesis' robot facts, de Leva segment masses).
"""
