# HandSupport-v0 ladder (thesis E10 + a push): the E10 sequence with the right foot lifted
# 5 cm, then, 1 s after the lift (t = 9 s), a push of growing impulse on the pelvis
# backwards (-x: the narrow direction of the left foot + hand support polygon) while the
# robot balances on the left foot and the right hand; 5 s of balance after the lift.
# Measured with seed 0 (torque mode, estimated base state):
#   level  impulse  MCB              MCB-ACT
#   P00     0 N s   survives         survives
#   P10    10 N s   survives         survives
#   P15    15 N s   survives         survives
#   P20    20 N s   falls at 10.5 s  survives
#   P25    25 N s   falls at  9.9 s  survives
#   P30    30 N s   falls at  9.8 s  falls at 11.0 s
# Forward (0 deg) and sideways (90 / 270 deg) pushes of 20 N s leave MCB standing.
# Why a push and not the lift height: MCB and MCB-ACT survive lifts of 5-30 cm, so a
# lift-height ladder would be saturated (the lift height is not what makes E10 hard).
# pd_hold keeps both feet down (it does not follow the sequence): with seed 0 it survives
# P15 and P20 and falls at P25 (10.8 s) and P30 (10.5 s).
env: wbc_bench/HandSupport-v0
description: >-
  switch the right hand (palm down on a handle) to support, lift the right foot 5 cm,
  balance on left foot + hand and take a backward push of growing impulse on the pelvis
  (thesis E10, contact switching + EUROBENCH push). MCB survives 15 N s and falls from
  20 N s on; MCB-ACT survives 25 N s and falls at 30 N s.
parameter: push_impulse
unit: N s
default_level: P00
common:
  lift_height: 0.05
  balance_seconds: 5.0
  push_direction: 180.0
levels:
  - name: P00
    value: 0.0
    kwargs: {push_impulse: 0.0}
  - name: P10
    value: 10.0
    kwargs: {push_impulse: 10.0}
  - name: P15
    value: 15.0
    kwargs: {push_impulse: 15.0}
  - name: P20
    value: 20.0
    kwargs: {push_impulse: 20.0}
  - name: P25
    value: 25.0
    kwargs: {push_impulse: 25.0}
  - name: P30
    value: 30.0
    kwargs: {push_impulse: 30.0}
