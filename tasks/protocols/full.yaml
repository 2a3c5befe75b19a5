# The publication protocol: every level of every ladder, 10 seeds, the ladders' own
# episode lengths (1740 simulated seconds per policy: ~30-45 min of MCB compute per core).
# Add an entry here when a new ladder (tasks/<category>.yaml) lands.
name: full
description: publication protocol - every level of every ladder, 10 seeds, full-length episodes
settle_s: 0.2
bootstrap: {reps: 10000, seed: 0}
entries:
  - ladder: stand
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: push
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: platform_tilt
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: platform_translation
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: slope
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: ridge
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: rough_terrain
    levels: all
    seeds: {start: 0, count: 10}
