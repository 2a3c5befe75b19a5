# Stairs-v0 ladder: the height of one step (28 cm deep, then the landing), step-to gait
# of the env's reference contact sequence (re-planned after each step), no toe-off, rail
# not used. Measured with seed 0 (torque mode, estimated base state; front knee: 99th
# percentile of its torque ratio while the upper foot supports):
#   level  height   MCB+ (reference)                    MCB
#   H05     5 cm    climbs (front knee 0.84)             climbs (0.83)
#   H10    10 cm    climbs (front knee at its limit)     climbs (at its limit)
#   H15    15 cm    falls at 15.6 s (rising onto the     climbs (at its limit)
#                   upper foot: knee at its limit)
#   H20    20 cm    falls                                falls at 18.5 s
# With the rear foot's toe-off (toe_off=0.35, E18) MCB+ climbs one step of 5-18 cm, and
# 18 cm also with the left hand on the rail (rail_support, rail_offset 0.45, rail_height 0.95).
# (All with the env's defaults: the feet's default weight distribution, feet_default, and
# elliptic friction cones with 2 noslip iterations.)
# pd_hold stands at the foot of the step without climbing at every level (seed 0): the
# category score counts falls only, so it scores 1.
env: wbc_bench/Stairs-v0
description: >-
  one step of growing height (28 cm deep), quasi-static step-to climb without toe-off
  (thesis 9.1.2). MCB+ climbs 5 and 10 cm and falls at 15 cm, MCB at 20 cm, where the
  knee of the leg that lifts the body reaches its torque limit.
parameter: step_height
unit: m
default_level: H05
common:
  n_steps: 1
  step_depth: 0.28
levels:
  - name: H05
    value: 0.05
    kwargs: {step_height: 0.05}
  - name: H10
    value: 0.10
    kwargs: {step_height: 0.10}
  - name: H15
    value: 0.15
    kwargs: {step_height: 0.15}
  - name: H20
    value: 0.20
    kwargs: {step_height: 0.20}
