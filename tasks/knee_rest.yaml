# KneeRest-v0 ladder (thesis E14 + a push): the E14 contact sequence (right hand on the
# wall from 0.5 s, right foot released at 1.5 s, the leg swung onto the knee rest 3.0-6.5 s,
# the knee a support at 6.8 s, the hand released at 8.8 s and its setpoint off the wall
# 10.3-10.8 s), then at 11.8 s a push of growing impulse on the pelvis backwards (-x)
# while the robot balances on the left foot and the right knee; 13.8 s episodes. A knee
# pad off the rest for half of the last 0.5 s is a failure (the knee left the rest).
# Measured with seeds 0 and 1 (torque mode, estimated base state):
#   level  impulse  MCB                      HMCB ("confined")
#   K00     0 N s   survives                 survives
#   K10    10 N s   survives                 survives
#   K15    15 N s   survives                 survives
#   K20    20 N s   survives                 survives
#   K25    25 N s   survives                 seed 0 falls at 13.4 s
#   K30    30 N s   falls at 12.3-12.5 s     seed 0 falls at 12.2 s
#   K40    40 N s   falls at 12.1-12.3 s     -
# On the standard protocol (seeds 0-4) MCB falls in 0/5 at K10, 2/5 at K25, 4/5 at K30;
# the reference (HMCB "confined") 0/5, 3/5, 5/5; MCB-PC 0/5, 0/5, 3/5.
# MCB-ACT leans into the wall and falls when the right foot is released (2.0 s, seed 0);
# pd_hold and zero do not follow the sequence (the knee never reaches the rest): they fail
# every level.
env: wbc_bench/KneeRest-v0
description: >-
  contact sequence of thesis E14 (feet -> right hand on a wall -> lift the right foot ->
  right knee, a point contact, on a rest -> release the hand), then a backward push of
  growing impulse on the pelvis while the robot balances on the left foot and the knee.
  MCB survives 25 N s and falls at 30 N s, HMCB survives 20 N s (seeds 0, 1).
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
