"""Reference policies: the thesis' controllers and simple baselines.

Every policy is obtained the same way::

    policy = make_policy("pd_hold", env)   # env: a wbc_bench env (wrapped or not)
    policy.reset()
    action = policy(obs)

A policy is a callable ``obs -> action`` with ``reset()``; it reads what it needs about
the robot from ``env.unwrapped.robot_spec`` and never hard-codes body names.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable, Protocol

__all__ = ["Policy", "make_policy", "POLICIES", "available_policies"]


class Policy(Protocol):
    def __call__(self, obs: Any) -> Any: ...

    def reset(self) -> None: ...


#: name -> ("module:Class", one-line description)
POLICIES: dict[str, tuple[str, str]] = {
    "zero": ("wbc_bench.controllers.baselines:ZeroPolicy", "no torque (falls): the lower bound"),
    "pd_hold": ("wbc_bench.controllers.baselines:PDHoldPolicy",
                "gravity compensation + joint PD hold of the nominal posture (torque mode)"),
    "mcb": ("wbc_bench.controllers.mcb:MCB", "multi-contact balancer MCB (thesis 6.1), estimated base state"),
    "mcb_plus": ("wbc_bench.controllers.mcb_plus:MCBPlus", "MCB+ (thesis 6.3): MCB with trajectory feedforward"),
    "mcb_pc": ("wbc_bench.controllers.mcb_pc:MCBPC", "MCB-PC (thesis 6.4): passivity control on movable/deformable ground"),
    "mcb_act": ("wbc_bench.controllers.mcb_act:MCBACT",
                "MCB-ACT (thesis 6.5): MCB with the automatic CoM task for high-force interaction"),
    "hmcb": ("wbc_bench.controllers.hmcb:HMCB",
             "HMCB (thesis 7.2): strict task hierarchy by null-space projection (hierarchy='com_over_int', "
             "'int_over_com', 'confined', 'flat')"),
    "lipm_mpc": ("wbc_bench.controllers.lipm_mpc:LIPMBalancer",
                 "LIPM-MPC (thesis 8.1): the LIPM's MPC with the momentum-based disturbance observer balances the "
                 "feet (use_disturbance=False: K_e = 0), the hands are compliances relative to the hip"),
    "li_mpc": ("wbc_bench.controllers.li_mpc:LockedInertiaBalancer",
               "LI-MPC (thesis 8.2): the locked-inertia model's MPC plans every contact's wrench from the previewed "
               "reference (20 Hz), tracked at 1 kHz"),
    "reference": ("wbc_bench.controllers.reference:ReferencePolicy",
                  "per category the thesis controller meant for it (MCB-PC on mats and rocker, MCB-ACT on "
                  "table push, box lift and hand support, MCB+ on stairs, HMCB 'confined' on the knees, "
                  "MCB elsewhere)"),
}


def available_policies() -> dict[str, str]:
    return {k: v[1] for k, v in POLICIES.items()}


def _load(path: str) -> Callable[..., Policy]:
    mod, _, cls = path.partition(":")
    if not cls:
        raise ValueError(f"policy {path!r}: expected 'module:Class'")
    try:
        return getattr(importlib.import_module(mod), cls)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"cannot load policy {path!r}: {e}") from e


#: Prefix of trained stable-baselines3 checkpoints: ``sb3:PATH`` (see
#: :mod:`wbc_bench.baselines.sb3_policy`; pass ``trust=True`` for a checkpoint git does not
#: track).
SB3_PREFIX = "sb3:"

#: Policy names with a prefix -> the ``module:Class`` that loads them (``Class(env, rest,
#: **kwargs)``), imported like any ``module:Class`` policy only when such a name is built.
PREFIX_LOADERS: dict[str, str] = {SB3_PREFIX: "wbc_bench.baselines.sb3_policy:SB3Policy"}


def _is_residual_env(env: Any) -> bool:
    """Whether ``env`` (or a wrapper inside it) takes residual actions added to MCB's
    (:class:`wbc_bench.baselines.residual.ResidualMCBWrapper`)."""
    for _ in range(64):  # the wrapper chain
        if getattr(type(env), "takes_residual_actions", False):
            return True
        inner = getattr(env, "env", None)
        if inner is None or inner is env:
            return False
        env = inner
    return False


def make_policy(name: str, env: Any, **kwargs: Any) -> Policy:
    """Build policy ``name`` (a registered name, ``module:Class`` or ``sb3:PATH``) for ``env``.

    Raises:
        ValueError: an unknown name; or a registered torque-command policy other than
            ``zero`` for a residual env (``wbc_bench/Residual*-v0``), whose actions are
            added to MCB's commands: build it for the inner env instead.
    """
    if name in POLICIES and name != "zero" and _is_residual_env(env):
        raise ValueError(
            f"policy {name!r} gives absolute torque commands, but this env is a residual env: its actions are "
            "added to MCB's (baselines/residual.py). Build the policy for the inner torque-mode env (env.env), "
            "or use 'zero' (a zero residual = plain MCB)")
    for prefix, loader in PREFIX_LOADERS.items():
        if name.startswith(prefix):
            return _load(loader)(env, name[len(prefix):], **kwargs)
    if name in POLICIES:
        factory = _load(POLICIES[name][0])
    elif ":" in name:
        factory = _load(name)
    else:
        raise ValueError(f"unknown policy {name!r}; registered: {sorted(POLICIES)} (or give 'module:Class')")
    return factory(env, **kwargs)
