# The publication protocol: every level of every ladder (all 20 categories; stand: its
# nominal and noisy levels, its model-error levels are in standard.yaml), 10 seeds,
# the ladders' own episode lengths: 1180 episodes, 8192 simulated seconds per policy
# (~2 h of MCB compute per core; the interaction, knee-rest and stairs ladders are the
# long ones).
# Add an entry here when a new ladder (tasks/<category>.yaml) lands.
name: full
description: publication protocol - every level of every ladder, 10 seeds, full-length episodes
settle_s: 0.2
bootstrap: {reps: 10000, seed: 0}
entries:
  - ladder: stand
    levels: [nominal, noisy, noisy_heavy]  # the model-error levels: standard.yaml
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
  - ladder: compliant_mat
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: rocker
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: body_sway
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: box_lift
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: table_push
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: hand_support
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: task_coupling
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: kneel
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: knee_support
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: knee_rest
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: table_press
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: wall_step
    levels: all
    seeds: {start: 0, count: 10}
  - ladder: stairs
    levels: all
    seeds: {start: 0, count: 10}
