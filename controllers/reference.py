"""The ``reference`` entry: per category the thesis controller meant for it.

The suite's reference policies are MCB (6.1) and its variants, each designed for a class
of tasks; ``reference`` runs, in each env, the one the thesis uses there (its experiments,
``../shared/REPRODUCTION.md``):

======================================  ==========  ==========================================
env                                     controller  thesis
======================================  ==========  ==========================================
CompliantMat-v0, Rocker-v0              MCB-PC      6.4: movable and deformable ground (E5, E6)
TablePush-v0, BoxLift-v0                MCB-ACT     6.5: high-force interaction, bearing weight (E8, E9)
HandSupport-v0                          MCB-ACT     6.5.2: the CoM shift before a support is released (E10)
Stairs-v0, CoMTracking-v0               MCB+        6.3 / 9.1.2: tracked trajectories, stair climbing (E4, E18)
Kneel-v0, KneeSupport-v0, KneeRest-v0   HMCB        7.3: confined spaces, the "confined" hierarchy (E13-E15)
TablePress-v0                           LIPM-MPC    8.1: interaction-aware balancing (E16)
WallStep-v0                             LI-MPC      8.2: anticipative balancing with a previewed reference (E17)
every other env                         MCB         6.1
======================================  ==========  ==========================================
"""

from __future__ import annotations

from typing import Any

__all__ = ["REFERENCE_CONTROLLERS", "REFERENCE_KWARGS", "ReferencePolicy", "reference_controller_for", "reference_kwargs_for"]

#: env class name -> the registered policy that is its thesis controller (default: "mcb")
REFERENCE_CONTROLLERS: dict[str, str] = {
    "CompliantMatEnv": "mcb_pc", "RockerEnv": "mcb_pc",
    "TablePushEnv": "mcb_act", "BoxLiftEnv": "mcb_act", "HandSupportEnv": "mcb_act",
    "StairsEnv": "mcb_plus", "CoMTrackingEnv": "mcb_plus",
    "KneelEnv": "hmcb", "KneeSupportEnv": "hmcb", "KneeRestEnv": "hmcb",
    "TablePressEnv": "lipm_mpc", "WallStepEnv": "li_mpc",
}
#: env class name -> the keyword arguments its thesis controller runs with there
REFERENCE_KWARGS: dict[str, dict[str, Any]] = {"KneelEnv": {"hierarchy": "confined"},
                                               "KneeSupportEnv": {"hierarchy": "confined"},
                                               "KneeRestEnv": {"hierarchy": "confined"}}


def reference_controller_for(env: Any) -> str:
    """The registered policy name of ``env``'s thesis controller (by its class or a base class)."""
    for cls in type(env.unwrapped).__mro__:
        if cls.__name__ in REFERENCE_CONTROLLERS:
            return REFERENCE_CONTROLLERS[cls.__name__]
    return "mcb"


def reference_kwargs_for(env: Any) -> dict[str, Any]:
    """The keyword arguments of ``env``'s thesis controller (:data:`REFERENCE_KWARGS`)."""
    for cls in type(env.unwrapped).__mro__:
        if cls.__name__ in REFERENCE_CONTROLLERS:
            return dict(REFERENCE_KWARGS.get(cls.__name__, {}))
    return {}


class ReferencePolicy:
    """The thesis controller of ``env``'s category (:data:`REFERENCE_CONTROLLERS`), built
    with ``kwargs``; ``controller_name`` says which. Attributes it does not have itself
    (``diagnostics``, ``support``, ...) are the controller's."""

    def __init__(self, env: Any, **kwargs: Any) -> None:
        from wbc_bench.controllers import make_policy

        self.controller_name = reference_controller_for(env)
        self.controller = make_policy(self.controller_name, env, **{**reference_kwargs_for(env), **kwargs})

    def __getattr__(self, name: str) -> Any:
        if name == "controller":  # not yet set (unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.controller, name)

    def reset(self) -> None:
        self.controller.reset()

    def __call__(self, obs: Any) -> Any:
        return self.controller(obs)
