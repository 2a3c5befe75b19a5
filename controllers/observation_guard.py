"""Validation of the observation entries a policy reads, before they reach its state.

A non-finite sample (NaN, inf) that reaches a filter, the base estimator or the cQP's
warm start stays there: every later tick computes from it. The reference policies
therefore screen what they read at the top of each call, with one compiled pass over the
entries (no allocation on a valid tick), and on a bad sample either

* ``on_bad_obs="hold"`` (default) — a sensor dropout: each bad entry is replaced by its
  last valid value for this tick, a quaternion key as a whole (its entries belong
  together); the tick is counted in the policy's diagnostics; or it raises
  :class:`ValueError` when there is no valid value to hold (a bad sample on the first
  tick after ``reset``) or after more than ``max_hold_ticks`` consecutive bad ticks (a
  failed sensor, not a dropout);
* ``on_bad_obs="raise"`` — :class:`ValueError` at once.

Either way the rejected values reach none of the policy's control state (filters, base
estimator, setpoints, cQP): a raising call leaves that state as it was before the call,
and the next valid observation is used as if the bad one had not come. The error
message names the observation key(s) and the indices inside each key (and the indices
in the flat observation for ``flat_obs=True`` envs), e.g. ``observation 'imu_gyro'[0]
is NaN``.

Bad entries: non-finite values; for a quaternion key (``imu_quat``, ``base_quat``) also
a norm below 1e-3, which no normalisation turns into a rotation.

Policy diagnostics (reset with the policy): ``bad_obs_ticks`` (calls with a bad entry
since the reset, held or raised), ``bad_obs_keys`` (key -> number of such calls in which
that key was bad) and ``bad_obs_last`` (the description of the last bad observation, or
None).

Cost on a valid tick: one compiled call per four keys read, no allocation; measured
0.9-1.3 us of MCB's ~55-75 us tick (Stand-v0, ticks with and without the screen
interleaved in one process), most of it the call's dispatch.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from wbc_bench.jit import inline_kernel, kernel

__all__ = ["ObservationGuard", "BAD_OBS_MODES", "QUATERNION_KEYS"]

#: the ``on_bad_obs`` choices
BAD_OBS_MODES = ("hold", "raise")
#: observation keys that are unit quaternions (held as a whole, checked for their norm)
QUATERNION_KEYS = frozenset({"imu_quat", "base_quat"})
#: a quaternion with a squared norm below this is not a rotation (norm 1e-3)
_QUAT_MIN_SQ = 1e-6


@inline_kernel
def _screen_one(x, is_quat, last, o0, o1):  # pragma: no cover - compiled
    """Whether the first ``o1 - o0`` entries of ``x`` are valid; the valid ones are copied
    to ``last[o0:o1]`` (a quaternion only as a whole: all finite, norm >= 1e-3)."""
    n = min(len(x), o1 - o0)
    if is_quat:
        s = 0.0
        fin = True
        for i in range(n):
            v = x[i]
            fin &= math.isfinite(v)
            s += v * v
        if not (fin and s >= _QUAT_MIN_SQ):
            return False
        for i in range(n):
            last[o0 + i] = x[i]
        return True
    ok = True
    for i in range(n):
        v = x[i]
        if math.isfinite(v):
            last[o0 + i] = v
        else:
            ok = False
    return ok


@kernel
def _screen4(a, b, c, d, last, meta):  # pragma: no cover - compiled
    """:func:`_screen_one` of four observation entries: entry j has the region
    ``meta[j]:meta[j + 1]`` of ``last`` and is a quaternion if ``meta[5 + j]``. True if
    all are valid. (One call per four keys: the call costs more than the loops.)"""
    ok = _screen_one(a, meta[5] != 0, last, meta[0], meta[1])
    ok &= _screen_one(b, meta[6] != 0, last, meta[1], meta[2])
    ok &= _screen_one(c, meta[7] != 0, last, meta[2], meta[3])
    ok &= _screen_one(d, meta[8] != 0, last, meta[3], meta[4])
    return ok


def _key_sizes(env: Any) -> dict[str, int]:
    """Size of each key of ``env``'s observation, for ``Dict`` and flat observations."""
    sp = env.observation_space
    if hasattr(sp, "spaces"):
        return {k: int(np.prod(s.shape)) for k, s in sp.spaces.items()}
    return {k: len(v) for k, v in env.obs_as_dict(np.zeros(sp.shape[0])).items()}


class ObservationGuard:
    """Screens the observation entries a policy reads (see the module docstring).

    Args:
        owner: the policy's name for the messages (e.g. ``"MCB"``).
        reads: ``(key, n)`` per observation key the policy reads: its first ``n`` entries
            (None: all, the size of the key in ``env``'s observation space).
        on_bad_obs: ``"hold"`` or ``"raise"``.
        max_hold_ticks: in ``"hold"`` mode, the most consecutive calls with a bad entry
            that are held; the next one raises.
        env: the (unwrapped) env: its observation space and, for the messages, the
            flat-observation indices.

    The counters live in :attr:`diagnostics`, the policy's diagnostics dict once the
    policy passes it to :meth:`reset`.
    """

    def __init__(self, owner: str, reads: Sequence[tuple[str, int | None]], on_bad_obs: str = "hold",
                 max_hold_ticks: int = 10, env: Any = None) -> None:
        if on_bad_obs not in BAD_OBS_MODES:
            raise ValueError(f"on_bad_obs={on_bad_obs!r}; valid: {BAD_OBS_MODES}")
        if int(max_hold_ticks) != max_hold_ticks or max_hold_ticks < 0:
            raise ValueError(f"max_hold_ticks={max_hold_ticks!r}: need an integer >= 0")
        self.owner = owner
        self.on_bad_obs = on_bad_obs
        self.max_hold_ticks = int(max_hold_ticks)
        self._env = env
        sizes = _key_sizes(env) if any(n is None for _, n in reads) else {}
        self.reads = tuple((str(k), int(sizes[k] if n is None else n)) for k, n in reads)
        sizes = [n for _, n in self.reads]
        self._off = np.r_[0, np.cumsum(sizes)].astype(np.int64)
        self._last = np.full(int(self._off[-1]), np.nan)  # the last valid value of each entry
        # groups of four keys for the kernel; the last padded with zero-length regions
        chunks = []
        for j in range(0, len(self.reads), 4):
            idx = list(range(j, min(j + 4, len(self.reads))))
            keys = [self.reads[i][0] for i in idx]
            quat = [keys[i] in QUATERNION_KEYS for i in range(len(idx))]
            off = [int(self._off[i]) for i in idx] + [int(self._off[idx[-1] + 1])]
            while len(keys) < 4:
                keys.append(keys[0])
                quat.append(False)
                off.append(off[-1])
            chunks.append((*keys, np.array(off + quat, dtype=np.int64)))
        self._chunks = tuple(chunks)
        self._run = 0  # consecutive calls with a bad entry
        self.diagnostics: dict[str, Any] = {}
        self.reset()

    def reset(self, diagnostics: dict[str, Any] | None = None) -> None:
        """Forget the held values and counts; write the counters into ``diagnostics``."""
        self._last[:] = np.nan
        self._run = 0
        if diagnostics is not None:
            self.diagnostics = diagnostics
        self.diagnostics.update(bad_obs_ticks=0, bad_obs_keys={}, bad_obs_last=None)

    def __call__(self, o: Mapping[str, Any], flat: bool = False) -> Mapping[str, Any]:
        """``o`` itself if every entry read is valid; else (``"hold"``) a new dict with the
        bad entries held, or :class:`ValueError`. ``flat``: ``o`` came from a flat
        observation (for the message's indices)."""
        if len(self._chunks) == 1:  # up to four keys (the 1 kHz path): one kernel call
            ka, kb, kc, kd, meta = self._chunks[0]
            ok = _screen4(o[ka], o[kb], o[kc], o[kd], self._last, meta)
        else:
            ok = True
            for ka, kb, kc, kd, meta in self._chunks:
                ok &= _screen4(o[ka], o[kb], o[kc], o[kd], self._last, meta)
        if ok:
            if self._run:
                self._run = 0
            return o
        return self._bad(o, flat)

    # ------------------------------------------------------------ bad ticks
    def _find(self, o: Mapping[str, Any], flat: bool) -> tuple[list[tuple[str, np.ndarray]], str]:
        """(key, bad indices) of each key read with a bad entry, and their description."""
        base = self._flat_offsets() if flat else None
        bad, parts = [], []
        for k, n in self.reads:
            x = np.asarray(o[k], dtype=float).reshape(-1)[:n]
            nan, inf = np.flatnonzero(np.isnan(x)), np.flatnonzero(np.isinf(x))
            if nan.size or inf.size:
                idx = np.union1d(nan, inf)
                txt = f"'{k}'" + ", ".join(f"{i.tolist()} is {kind}" for i, kind in ((nan, "NaN"), (inf, "inf"))
                                           if i.size)
                if base is not None and k in base:
                    txt += f" (flat observation indices {(base[k] + idx).tolist()})"
            elif k in QUATERNION_KEYS and float(x @ x) < _QUAT_MIN_SQ:
                idx = np.arange(x.size)
                txt = f"'{k}' has norm {math.sqrt(float(x @ x)):.3g} (not a rotation)"
            else:
                continue
            bad.append((k, idx))
            parts.append(txt)
        return bad, f"{self.owner}: observation " + "; ".join(parts)

    def _flat_offsets(self) -> dict[str, int] | None:
        """Where each key starts in the env's flat observation (None: no flat env)."""
        sp = getattr(self._env, "observation_space", None)
        if sp is None or hasattr(sp, "spaces") or not sp.shape:
            return None
        d = self._env.obs_as_dict(np.arange(sp.shape[0], dtype=float))
        return {k: int(v[0]) for k, v in d.items() if len(v)}

    def _bad(self, o: Mapping[str, Any], flat: bool) -> Mapping[str, Any]:
        bad, msg = self._find(o, flat)
        if not bad:  # (the kernel and the NumPy check agree; kept for safety)
            return o
        self._run += 1
        dg = self.diagnostics
        dg["bad_obs_ticks"] += 1
        keys = dg["bad_obs_keys"]
        for k, _ in bad:
            keys[k] = keys.get(k, 0) + 1
        dg["bad_obs_last"] = msg
        if self.on_bad_obs == "raise":
            raise ValueError(f"{msg} (on_bad_obs='raise')")
        if self._run > self.max_hold_ticks:
            raise ValueError(f"{msg}: {self._run} consecutive bad ticks, more than max_hold_ticks="
                             f"{self.max_hold_ticks} (a failed sensor, not a dropout)")
        held = dict(o)
        for k, idx in bad:
            j = [r[0] for r in self.reads].index(k)
            o0, o1 = int(self._off[j]), int(self._off[j + 1])
            x = np.array(o[k], dtype=float).reshape(-1)
            prev = self._last[o0:o1]
            if k in QUATERNION_KEYS:
                idx = np.arange(o1 - o0)
            x[idx] = prev[idx]
            if not np.isfinite(x[idx]).all():
                raise ValueError(f"{msg}, and there is no valid sample to hold (none since the reset)")
            held[k] = x
        return held
