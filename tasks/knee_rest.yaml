# KneeRest-v0 ladder (thesis E14 + a push): the E14 contact sequence (right hand on the
# wall from 0.5 s, right foot released at 1.5 s, the leg swung onto the knee rest 3.0-6.5 s,
# the knee a support at 6.8 s, the hand released at 8.8 s), then at 10.3 s a push of
# growing impulse on the pelvis backwards (-x) while the robot balances on the left foot
# and the right knee; 12.3 s episodes. A knee that carries < 25 N over the last 0.5 s is
# a failure (the knee left the rest). Measured with seeds 0 and 1 (torque mode, estimated
# base state):
#   level  impulse  MCB                            HMCB ("confined")
#   K00     0 N s   survives                       survives
#   K10    10 N s   survives                       survives
#   K15    15 N s   survives                       survives (seed 0)
#   K20    20 N s   survives                       survives
#   K25    25 N s   seed 0: the knee leaves the    -
#                   rest (knee_failed)
#   K30    30 N s   falls at 10.8-11.4 s           falls at 10.7 s
#   K40    40 N s   falls at 10.6-11.1 s           falls at 10.5 s
# pd_hold and zero do not follow the sequence (the knee never reaches the rest): they fail
# every level.
env: wbc_bench/KneeRest-v0
description: >-
  contact sequence of thesis E14 (feet -> right hand on a wall -> lift the right foot ->
  right knee, a point contact, on a rest -> release the hand), then a backward push of
  growing impulse on the pelvis while the robot balances on the left foot and the knee.
  MCB and HMCB survive 20 N s and fall at 30 N s (seeds 0, 1).
parameter: push_impulse
unit: N s
default_level: K00
common:
  push_direction: 180.0
levels:
  - name: K00
    value: 0.0
    kwargs: {push_impulse: 0.0}
  - name: K10
    value: 10.0
    kwargs: {push_impulse: 10.0}
  - name: K15
    value: 15.0
    kwargs: {push_impulse: 15.0}
  - name: K20
    value: 20.0
    kwargs: {push_impulse: 20.0}
  - name: K25
    value: 25.0
    kwargs: {push_impulse: 25.0}
  - name: K30
    value: 30.0
    kwargs: {push_impulse: 30.0}
  - name: K40
    value: 40.0
    kwargs: {push_impulse: 40.0}
