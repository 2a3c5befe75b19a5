"""The registry of the cQP backends: ``register_backend``, ``available_backends``, ``make_backend``."""

from __future__ import annotations

from typing import Any, Callable

from wbc_bench.wbc.qp import backend_daqp, backend_osqp, backend_quadprog
from wbc_bench.wbc.qp.types import QPBackend, UnknownBackend

_REGISTRY: dict[str, Callable[..., QPBackend]] = {}


def register_backend(name: str, factory: Callable[..., QPBackend]) -> None:
    """Register a backend factory under ``name`` (``factory(**options)``)."""
    _REGISTRY[name] = factory


def available_backends() -> tuple[str, ...]:
    """Names of the backends whose packages imported, default ("daqp") first."""
    return tuple(sorted(_REGISTRY, key=lambda k: (k != "daqp", k)))


def make_backend(name: str, **options: Any) -> QPBackend:
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise UnknownBackend(
            f"QP backend {name!r} is not available; available: {available_backends()}"
        ) from None
    return factory(**options)


# a backend whose package is missing is simply not offered
if backend_daqp._daqp is not None:
    register_backend("daqp", backend_daqp.DaqpBackend)
if backend_osqp._osqp is not None:
    register_backend("osqp", backend_osqp.OsqpBackend)
if backend_quadprog._quadprog is not None:
    register_backend("quadprog", backend_quadprog.QuadprogBackend)


