"""wbc-bench: a Gymnasium benchmark suite for multi-contact balancing of torque-controlled humanoids.

Importing the package registers the ``wbc_bench/<Category>-v0`` environments.
"""

from wbc_bench.registration import ENVS, register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["ENVS", "register_envs", "__version__"]
