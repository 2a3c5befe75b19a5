"""wbc-bench: a Gymnasium benchmark suite for multi-contact balancing of torque-controlled humanoids.

Importing the package registers the ``wbc_bench/<Category>-v0`` environments.
"""

import os as _os

# Headless rendering: without a display, use EGL unless the user chose a backend.
if not _os.environ.get("DISPLAY") and not _os.environ.get("WAYLAND_DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

from wbc_bench.registration import ENVS, register_envs  # noqa: E402

__version__ = "0.1.0"

register_envs()

__all__ = ["ENVS", "register_envs", "__version__"]
