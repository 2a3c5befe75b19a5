"""Robot models: builders of the simulated robots (MjSpec) and their :class:`~wbc_bench.wbc.robot_spec.RobotSpec`.

``toro_like``: the TORO-like humanoid (the thesis' robot facts, de Leva segment masses).
``zoo``: published humanoids from example-robot-data (TALOS, G1, IHMC Alexander), built from their URDF.
``catalog``: the envs' ``robot=`` names (:func:`list_robots`, :func:`get_robot`).
"""

from __future__ import annotations

__all__ = ["list_robots", "get_robot"]


def list_robots() -> list[str]:
    """The names an env's ``robot=`` kwarg takes (:func:`wbc_bench.robots.catalog.list_robots`)."""
    from wbc_bench.robots.catalog import list_robots as _list

    return _list()


def get_robot(name: str):
    """The :class:`~wbc_bench.robots.catalog.Robot` called ``name``."""
    from wbc_bench.robots.catalog import get_robot as _get

    return _get(name)
