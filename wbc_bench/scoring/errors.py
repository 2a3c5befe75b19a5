"""The exceptions of the scoring commands and the exit codes they map to.

=====  =====================================================================
code   meaning
=====  =====================================================================
0      success (``score``: every score at or above its bar)
1      ``score`` only: a score below its ``--fail-under`` bar or the baseline
2      bad input: arguments, protocol, policy name, results/baseline files,
       output paths — found before or without running an episode
3      the evaluation crashed: an episode raised (policy or env error, NaN
       action, controller exception) or a worker was lost
130    interrupted (Ctrl-C / SIGINT); a resumable checkpoint is left intact
=====  =====================================================================
"""

from __future__ import annotations

__all__ = ["EXIT_OK", "EXIT_BELOW_BAR", "EXIT_BAD_INPUT", "EXIT_CRASHED", "EXIT_INTERRUPTED",
           "EvaluationError", "WorkerLost"]

EXIT_OK = 0
EXIT_BELOW_BAR = 1
EXIT_BAD_INPUT = 2
EXIT_CRASHED = 3
EXIT_INTERRUPTED = 130


class EvaluationError(RuntimeError):
    """An episode of an evaluation failed (the policy or the env raised, or its worker
    was lost). ``key`` names the episode (``category/level/seed``), ``cause_type`` the
    original exception's type name."""

    def __init__(self, message: str, key: str | None = None, cause_type: str | None = None) -> None:
        super().__init__(message)
        self.key = key
        self.cause_type = cause_type


class WorkerLost(EvaluationError):
    """A worker process died (killed, segfault, out of memory) while running an episode."""
