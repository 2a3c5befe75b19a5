# The CI protocol: a few short episodes per category, about 1-2 min of compute for MCB
# on one core (~1 min with --workers 2). Each perturbation ladder is cut to three
# levels that bracket where pd_hold and MCB fail (see the ladder files' notes), so the
# scores discriminate. Two seeds only: the CIs are wide; publish with full.yaml.
name: quick
description: CI protocol - stand (3 s) plus 3 levels each of push, platform tilt and platform translation (4 s), 2 seeds
settle_s: 0.2
bootstrap: {reps: 2000, seed: 0}
entries:
  - ladder: stand
    levels: [nominal, noisy, noisy_heavy]
    seeds: [0, 1]
    episode_seconds: 3.0
  - ladder: push
    levels: [J20, J28, J35]
    seeds: [0, 1]
  - ladder: platform_tilt
    levels: [A2, A20, A25]
    seeds: [0, 1]
  - ladder: platform_translation
    levels: [D20, D30, D35]
    seeds: [0, 1]
