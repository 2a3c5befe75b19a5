"""Types of the wrench-distribution cQP: errors, status, solution, the backend protocol, G0."""

from __future__ import annotations

import enum
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np




#: Gravity compensation direction of (3.20): m * G0 is the wrench the supports
#: must produce at the CoM for a robot at rest (world z up, 9.81 m/s^2).
G0 = np.array([0.0, 0.0, 9.81, 0.0, 0.0, 0.0])

#: The objective's weights, Table 6.1: the diagonals of Q_c (the CoM wrench), Q_int
#: (interaction wrenches) and Q_sup (support wrenches), each (force, torque) entries,
#: Q_c >> Q_int >> Q_sup.
QP_WEIGHTS: dict[str, tuple[float, float]] = {"Q_c": (1e3, 1e3), "Q_int": (1e1, 1e1), "Q_sup": (1e-3, 1e-2)}


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------
class WrenchQPError(Exception):
    """Base class of the errors raised by this module."""


class InvalidQPInput(WrenchQPError, ValueError):
    """An input to the wrench QP has a wrong shape or non-finite entries."""


class UnknownBackend(WrenchQPError, ValueError):
    """The requested QP backend is not registered / its package is missing."""


class QPNotReady(WrenchQPError, RuntimeError):
    """``solve()`` was called before the first ``update()``."""


# --------------------------------------------------------------------------
# Solution
# --------------------------------------------------------------------------
class QPStatus(enum.Enum):
    OPTIMAL = "optimal"
    FALLBACK = "fallback"


class QPSolution(NamedTuple):
    """Result of one :meth:`WrenchDistributionQP.solve` call.

    Attributes:
        F: end-effector wrenches (6 psi,), world-aligned at each frame origin.
        status: OPTIMAL, or FALLBACK (the backend failed; F is the last optimal
            solution, or the unconstrained weighted LS solution at first tick).
        solve_time_s: wall-clock time of ``solve()`` [s]: data hand-over to the
            backend, the solve and the feasibility check.
        iterations: backend iterations, where the backend reports them.
        n_fallbacks: cumulative number of FALLBACK results of this QP object.
        n_ls_fallbacks: how many of them had no optimal solution yet and used the
            unconstrained weighted least-squares solution (which ignores the contact
            models and the torque limits).
        backend_status: the backend's own status (exit flag / text), for logs.
        max_violation: max over all rows of (row value - bound) of the solver's
            returned point [N or Nm]; <= 0 when strictly inside.
    """

    F: np.ndarray
    status: QPStatus
    solve_time_s: float
    iterations: int | None
    n_fallbacks: int
    backend_status: Any = None
    max_violation: float = float("nan")
    n_ls_fallbacks: int = 0

    @property
    def ok(self) -> bool:
        return self.status is QPStatus.OPTIMAL




# --------------------------------------------------------------------------
# Backends
# --------------------------------------------------------------------------
@runtime_checkable
class QPBackend(Protocol):
    """Dense QP  min 1/2 x'Hx + f'x  s.t.  lb <= A x <= ub  (+-inf allowed).

    ``setup`` is called once with arrays of the final shape (the backend may
    allocate there); ``update`` afterwards with new values of the same shape;
    ``solve`` returns ``(x, ok)`` and must not raise for solver failures;
    ``x`` must be an array the backend does not reuse (it is handed to the
    caller as ``QPSolution.F``).  Backends must not modify the arrays passed
    in; they may hold references to them until the next ``solve``.
    """

    name: str
    iterations: int | None
    status: Any
    #: row violation [N, Nm] up to which a result counts as feasible
    default_feasibility_tol: float

    def setup(self, H: np.ndarray, f: np.ndarray, A: np.ndarray,
              lb: np.ndarray, ub: np.ndarray) -> None: ...

    def update(self, H: np.ndarray, f: np.ndarray, A: np.ndarray,
               lb: np.ndarray, ub: np.ndarray) -> None: ...

    def solve(self) -> tuple[np.ndarray, bool]: ...


