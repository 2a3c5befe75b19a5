# Stairs-v0 ladder: the height of one step (28 cm deep, then the landing), step-to gait
# of the env's reference contact sequence, no toe-off, rail not used. Measured with seed
# 0 (torque mode, estimated base state):
#   level  height   MCB+ (reference)                    MCB
#   H05     5 cm    climbs                               climbs (knee peak 0.84)
#   H10    10 cm    climbs                               climbs
#   H15    15 cm    falls at 14.9 s (rising onto the     falls at 16.0 s (placing the
#                   upper foot: knee at its limit)       rear foot)
#   H20    20 cm    falls at 14.8 s                      falls at 14.9 s
# The thesis climbs 18 cm steps only with toe-off and the hand rail (E18), not
# implemented yet. Three 5 cm steps: MCB+ climbs two and falls on the third (issue note).
env: wbc_bench/Stairs-v0
description: >-
  one step of growing height (28 cm deep), quasi-static step-to climb without toe-off
  (thesis 9.1.2). MCB+ and MCB climb 5 and 10 cm and fall at 15 cm, where the knee of
  the leg that lifts the body reaches its torque limit.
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
