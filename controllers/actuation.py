"""The env's torque action from joint torques: tau / tau_max, clipped to the (6.112) limits."""

from __future__ import annotations

import math

from wbc_bench.jit import kernel

__all__ = ["normalized_action"]


@kernel
def normalized_action(tau, idx, tau_max, out):  # pragma: no cover - compiled
    """out[k] = tau[idx[k]] / tau_max[k] clipped to [-1, 1] (the env's normalized torque
    action). Returns whether every tau[idx[k]] is finite (an inf would pass the clip as
    +-1)."""
    ok = True
    for k in range(idx.shape[0]):
        t = tau[idx[k]]
        ok &= math.isfinite(t)
        a = t / tau_max[k]
        out[k] = 1.0 if a > 1.0 else (-1.0 if a < -1.0 else a)
    return ok
