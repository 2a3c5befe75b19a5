"""RL baselines: stable-baselines3 configs, training, checkpoints, residual RL on MCB.

* :mod:`~wbc_bench.baselines.config` — ``configs/<algo>_<Env>.yaml``, validated on load;
* :mod:`~wbc_bench.baselines.train` — ``wbc-bench train`` (vectorized envs, VecNormalize,
  TensorBoard, checkpoints, the PI evaluation callback, progress bar, seeded);
* :mod:`~wbc_bench.baselines.sb3_policy` — ``SB3Policy``: a checkpoint as a policy,
  ``make_policy("sb3:PATH", env)`` (pickle-based: outside the repository needs ``trust``);
* :mod:`~wbc_bench.baselines.residual` — MCB at 1 kHz + bounded residual torques of an
  agent at 50 Hz (``make_residual_env``, ``wbc_bench/ResidualPush-v0``);
* :mod:`~wbc_bench.baselines.evaluation` — PIs of an agent during training.

Training needs the ``rl`` extra (``pip install 'wbc-bench[rl]'``); importing this package
does not import torch.
"""

__all__ = ["config", "train", "sb3_policy", "residual", "evaluation"]
