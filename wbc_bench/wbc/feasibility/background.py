"""Work of the control tick done in a helper process, ahead of the tick that uses it.

A feasible-wrench polyhedron (Fig. 3.11: Minkowski sum and V -> H conversion in 6-D)
takes 20-500 ms to build; inside a 1 kHz control tick that is a stall of hundreds of
ticks. The thesis builds it "offline ... as soon as the contact configuration is known"
(3.6); a thread would not take it off the tick here: a build holds Python's GIL for tens
of ms at a time (measured with MCB-ACT on Stand-v0 and a build thread beside it: p99 tick
4.6 ms, max 19 ms; alone 0.37 / 0.47 ms). So such work runs in one helper process per
Python process (started on first use: ``python -m wbc_bench.wbc.feasibility.background``),
as calls of module-level functions: the same code on the same inputs, so the same numbers.

A consumer :func:`submit` s a call when its inputs are known and :func:`collect` s the
result at a tick of its own choosing (MCB-ACT: a fixed delay after a contact
configuration appears), so a run is the same whatever the machine's speed: a call that is
not done by then is waited for, and the wait is returned for the caller to count (a
simulation that runs faster than real time waits for work that a real-time system runs
beside its control loop).

Results cross the pipe as pickled bytes inside a small frame (job id, bytes): the reader
thread that receives them only stores the bytes, and :func:`collect` unpickles them in the
calling thread at the tick it chose. Unpickling a polyhedron (100-300 us) in the reader
thread would run whenever the tick released the GIL (a pipe write, a blocking call) and
land in a tick that has nothing to do with it; a discarded result is never unpickled.
"""

from __future__ import annotations

import atexit
import os
import pickle
import struct
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import IO, Any, Callable

__all__ = ["Job", "HelperError", "start", "submit", "collect", "ready", "prefetch", "discard", "shutdown",
           "helper_pid"]

_HEADER = struct.Struct("<Q")


class HelperError(RuntimeError):
    """The helper process failed (exited, or its pipe broke); the message says how."""


@dataclass
class Job:
    """A submitted call: :func:`collect` returns its value."""

    id: int
    name: str
    helper: "_Helper | None" = field(default=None, repr=False, compare=False)
    submitted: float = field(default_factory=time.perf_counter)
    value: Any = None
    error: BaseException | None = None  # the exception the call raised
    collected: bool = False  # the result (value or error) is here

    def __getstate__(self) -> dict:
        return {**self.__dict__, "helper": None}  # a copy cannot collect from this process' helper

    @classmethod
    def done_with(cls, value: Any, name: str = "local") -> "Job":
        """A job whose value is already known (e.g. computed in the tick)."""
        return cls(-1, name, value=value, collected=True)


def _write(fh: IO[bytes], obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    fh.write(_HEADER.pack(len(data)))
    fh.write(data)
    fh.flush()


def _read(fh: IO[bytes]) -> Any:
    head = fh.read(_HEADER.size)
    if len(head) < _HEADER.size:
        raise EOFError
    n = _HEADER.unpack(head)[0]
    data = fh.read(n)
    if len(data) < n:
        raise EOFError
    return pickle.loads(data)


class _Helper:
    """The helper process and its pipes (one per Python process; restarted after a fork)."""

    def __init__(self) -> None:
        env = dict(os.environ)
        for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env.setdefault(k, "1")  # one core: it runs beside the control loop
        self.pid = os.getpid()
        self.proc = subprocess.Popen([sys.executable, "-m", "wbc_bench.wbc.feasibility.background"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, close_fds=True)
        self.next_id = 0
        self.results: dict[int, bytes] = {}  # job id -> pickled (value, exception)
        self.discarded: set[int] = set()
        self.failure: str | None = None  # set when the helper's output ends
        self.lock = threading.Lock()  # the writes
        self.cond = threading.Condition()  # results, discarded, failure
        # results are read as they come (a blocked read releases the GIL), so that a
        # collect knows whether it had to wait
        self.reader = threading.Thread(target=self._read_results, name="wbc-bench-helper-reader", daemon=True)
        self.reader.start()

    def _read_results(self) -> None:
        while True:
            try:
                rid, payload = _read(self.proc.stdout)
            except BaseException as err:  # noqa: BLE001 - the end of the output, or an unreadable result
                with self.cond:
                    self.failure = "its output ended" if isinstance(err, EOFError) else f"unreadable output ({err!r})"
                    self.cond.notify_all()
                if not isinstance(err, EOFError):
                    self.proc.kill()
                return
            with self.cond:
                if rid in self.discarded:
                    self.discarded.discard(rid)
                else:
                    self.results[rid] = payload
                    self.cond.notify_all()

    def send(self, fn: Callable[..., Any], args: tuple) -> int:
        with self.lock:
            tid = self.next_id
            self.next_id += 1
            try:
                _write(self.proc.stdin, (tid, pickle.dumps((fn, args), protocol=pickle.HIGHEST_PROTOCOL)))
            except (BrokenPipeError, OSError) as exc:
                raise HelperError(f"the helper process (pid {self.proc.pid}) is gone "
                                  f"(exit code {self.proc.poll()}): {exc}") from exc
        return tid

    def wait(self, tid: int) -> tuple[bytes, float]:
        """(pickled (value, exception), seconds waited) of job ``tid``."""
        with self.cond:
            t0 = time.perf_counter()
            waited = 0.0
            while tid not in self.results:
                if self.failure is not None:
                    raise HelperError(f"the helper process (pid {self.proc.pid}, exit code {self.proc.poll()}): "
                                      f"{self.failure} before it returned job {tid}")
                self.cond.wait()
                waited = time.perf_counter() - t0
            payload = self.results.pop(tid)
        return payload, waited

    def discard(self, tid: int) -> None:
        with self.cond:
            if self.results.pop(tid, None) is None:
                self.discarded.add(tid)

    def close(self) -> None:
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5.0)
        except Exception:  # noqa: BLE001 - best effort at exit
            self.proc.kill()


_HELPER: _Helper | None = None
_HELPER_LOCK = threading.Lock()


def _helper() -> _Helper:
    global _HELPER
    with _HELPER_LOCK:
        if _HELPER is None or _HELPER.pid != os.getpid() or _HELPER.failure is not None:
            # first use, a forked child (the parent's pipes are not ours), or a dead helper
            _HELPER = _Helper()
        return _HELPER


def start() -> None:
    """Start the helper process now (it imports for about a second) rather than at the first
    :func:`submit`; a no-op when it runs."""
    _helper()


def helper_pid() -> int | None:
    """The helper process' pid (None before the first :func:`start` or :func:`submit`)."""
    h = _HELPER
    return None if h is None or h.pid != os.getpid() else h.proc.pid


def submit(fn: Callable[..., Any], *args: Any) -> Job:
    """Start ``fn(*args)`` in the helper process (``fn`` a module-level function, the
    arguments picklable; taken as they are now)."""
    h = _helper()
    return Job(h.send(fn, args), getattr(fn, "__qualname__", repr(fn)), helper=h)


def _receive(job: Job) -> float:
    """Wait for ``job``'s result and unpickle it into the job (its value, or the exception
    the call raised); the seconds waited."""
    h = job.helper
    if h is None or h.pid != os.getpid():
        raise HelperError(f"job {job.id} ({job.name}) was submitted in another process")
    payload, waited = h.wait(job.id)
    try:
        job.value, job.error = pickle.loads(payload)
    except Exception as err:  # noqa: BLE001 - e.g. a class this process cannot import
        raise HelperError(f"job {job.id} ({job.name}): its result does not unpickle here: {err!r}") from err
    job.collected = True
    return waited


def collect(job: Job) -> tuple[Any, float]:
    """The value of ``job`` and the time (s) this call waited for it (0 when it was
    done, or :func:`prefetch` ed). A call that raised raises its exception here (at
    every collect)."""
    waited = 0.0 if job.collected else _receive(job)
    if job.error is not None:
        raise job.error
    return job.value, waited


def ready(job: Job) -> bool:
    """Whether :func:`collect` would return without waiting: the result has arrived (or
    was received)."""
    if job.collected:
        return True
    h = job.helper
    return h is not None and h.pid == os.getpid() and job.id in h.results


def prefetch(job: Job) -> bool:
    """Unpickle ``job``'s result now if it has arrived (without raising the call's
    exception: :func:`collect` does); True if the job now holds its result. A consumer
    calls it at a tick with time to spare, ahead of the tick that collects it
    (unpickling a polyhedron takes 0.1-0.7 ms)."""
    if not ready(job):
        return False
    if not job.collected:
        _receive(job)
    return True


def discard(job: Job) -> None:
    """Drop a job that will not be collected (its result is thrown away on arrival)."""
    h = job.helper
    if not job.collected and h is not None and h.pid == os.getpid():
        h.discard(job.id)


def shutdown() -> None:
    """Stop the helper process (it is started again on the next :func:`submit`)."""
    global _HELPER
    with _HELPER_LOCK:
        h, _HELPER = _HELPER, None
    if h is not None and h.pid == os.getpid():
        h.close()


atexit.register(shutdown)


def _serve() -> None:  # pragma: no cover - runs in the helper process
    """The helper's loop: (id, pickled (fn, args)) in, (id, pickled (fn(*args) or None,
    exception or None)) out."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything printed goes to stderr, not into the protocol
    inp = sys.stdin.buffer
    while True:
        try:
            tid, call = _read(inp)
        except EOFError:
            return
        try:
            fn, args = pickle.loads(call)
            res = (fn(*args), None)
        except Exception as exc:  # noqa: BLE001 - returned to the consumer, raised there
            res = (None, exc)
        try:
            payload = pickle.dumps(res, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # noqa: BLE001 - an unpicklable result or exception
            payload = pickle.dumps((None, RuntimeError(f"{type(exc).__name__} pickling the result of job {tid}: {exc}")),
                                   protocol=pickle.HIGHEST_PROTOCOL)
        _write(out, (tid, payload))


if __name__ == "__main__":  # pragma: no cover
    _serve()
