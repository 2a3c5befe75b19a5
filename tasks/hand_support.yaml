# HandSupport-v0 ladder (thesis E10): how high the right foot is lifted while the robot
# balances on the left foot and the right hand on the handle (5 s after the lift).
# Measured with seed 0 (torque mode, estimated base state): foot height reached / mean
# vertical handle force / max torque ratio
#   level  lift   MCB                        MCB-ACT
#   L05    5 cm   4.2 cm, 201 N, 0.89        4.4 cm, 120 N, 0.55
#   L10   10 cm   9.8 cm, 201 N, 0.93        9.8 cm, 120 N, 0.55
#   L15   15 cm  15.1 cm, 201 N, 0.98       14.9 cm, 120 N, 0.55
#   L20   20 cm  20.0 cm, 196 N, 1.00       19.8 cm, 120 N, 0.55
#   L25   25 cm  25.0 cm, 191 N, 1.00       24.8 cm, 120 N, 0.55
#   L30   30 cm  30.0 cm, 186 N, 1.00       29.8 cm, 120 N, 0.55
# MCB keeps its CoM between the feet, so the hand carries ~27 % of the weight and an arm
# joint reaches its torque limit from 20 cm on, but MCB survives every level: the ladder
# does NOT find MCB's limit (the lift height is not what makes E10 hard; MCB-ACT's
# advantage is the lower hand load and torque ratio).
env: wbc_bench/HandSupport-v0
description: >-
  switch the right hand (palm down on a handle) to support, release and lift the right
  foot by a growing height, balance on left foot + hand (thesis E10, contact
  switching). MCB survives 5-30 cm (saturated).
parameter: lift_height
unit: m
default_level: L05
common:
  balance_seconds: 5.0
levels:
  - name: L05
    value: 0.05
    kwargs: {lift_height: 0.05}
  - name: L10
    value: 0.10
    kwargs: {lift_height: 0.10}
  - name: L15
    value: 0.15
    kwargs: {lift_height: 0.15}
  - name: L20
    value: 0.20
    kwargs: {lift_height: 0.20}
  - name: L25
    value: 0.25
    kwargs: {lift_height: 0.25}
  - name: L30
    value: 0.30
    kwargs: {lift_height: 0.30}
