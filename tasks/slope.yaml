# Slope-v0 ladder: facing uphill on a rigid inclined plane (ground_friction 1.0), pushed
# downhill (backwards) on the pelvis with 20 N s (0.1 s) at t = 1 s, 4 s episodes.
# Outcomes measured with seed 0 (torque mode, MCB with the estimated base state; exact
# friction: elliptic cones, impratio 100; see envs/stance.py):
#   level  angle     MCB                  pd_hold
#   S00     0 deg    survives             survives
#   S05     5 deg    survives             falls at 3.17 s
#   S10    10 deg    survives (default)   falls at 2.91 s
#   S12    12.5 deg  survives             falls at 2.82 s
#   S15    15 deg    falls at 2.85 s      falls at 2.74 s
#   S20    20 deg    falls at 2.36 s      falls at 2.58 s
# Why the push: quiet stance on the slope does not discriminate (pd_hold, a stiff joint
# PD holding the slope posture, stands on 36 deg; MCB falls beyond 19.5 deg, where its
# inscribed friction pyramid mu / sqrt 2 = 0.354 with mu = 0.5 cannot hold the slope).
# Measure with: python -c "import gymnasium as gym, wbc_bench; ..." (the loop of
# tests/helpers.run_policy over these kwargs), or `wbc-bench run wbc_bench/Slope-v0
# --policy mcb --seconds 4 --env-kwarg angle=10 --env-kwarg push_impulse=20`.
env: wbc_bench/Slope-v0
description: >-
  facing uphill on a rigid inclined plane (ground_friction 1.0), pushed downhill with
  20 N s at 1 s. Seed 0, 4 s: pd_hold falls from 5 deg on, MCB survives 12.5 deg and
  falls at 15 deg.
parameter: angle
unit: deg
default_level: S10
common:
  episode_seconds: 4.0
  direction: 0.0
  push_impulse: 20.0
  push_direction: 180.0
  push_time: 1.0
levels:
  - name: S00
    value: 0.0
    kwargs: {angle: 0.0}
  - name: S05
    value: 5.0
    kwargs: {angle: 5.0}
  - name: S10
    value: 10.0
    kwargs: {angle: 10.0}
  - name: S12
    value: 12.5
    kwargs: {angle: 12.5}
  - name: S15
    value: 15.0
    kwargs: {angle: 15.0}
  - name: S20
    value: 20.0
    kwargs: {angle: 20.0}
