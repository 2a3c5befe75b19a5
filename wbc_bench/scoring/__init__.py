"""Scoring: EUROBENCH-style performance indicators, protocols, evaluation, leaderboard.

* :mod:`~wbc_bench.scoring.pis` — every PI as a pure function of per-step arrays;
* :class:`~wbc_bench.scoring.wrapper.ScoreWrapper` — puts an episode's PIs in the final
  ``info["pis"]`` (works in vector envs);
* :mod:`~wbc_bench.scoring.protocol` — ``tasks/protocols/*.yaml`` (ladders x levels x seeds);
* :mod:`~wbc_bench.scoring.evaluate` — the resumable runner (local processes or Ray);
* :mod:`~wbc_bench.scoring.aggregate` — category scores, IQM, stratified bootstrap CIs;
* :mod:`~wbc_bench.scoring.leaderboard`, :mod:`~wbc_bench.scoring.gate`,
  :mod:`~wbc_bench.scoring.eurobench` — the ``leaderboard``, ``score`` and
  ``export-eurobench`` commands.

The PI table (definition, unit, source) is ``docs/pis.md``.
"""

from wbc_bench.scoring.pis import PI_KEYS, episode_pis
from wbc_bench.scoring.wrapper import ScoreWrapper

__all__ = ["PI_KEYS", "episode_pis", "ScoreWrapper"]
