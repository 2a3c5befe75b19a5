# HandSupport-v0 ladder (thesis E10): how high the right foot is lifted while the robot
# balances on the left foot and the right hand (5 s after the lift). Measured with seed 0
# (torque mode, MCB, estimated base state): MCB survives every level and reaches the
# height within 8 mm (5 cm: 4.2 cm; 10: 9.8; 15: 15.1; 20: 20.1). The ladder does not
# yet find MCB's limit; MCB-ACT falls at every level (its CoM shift before the release,
# see the issue note).
env: wbc_bench/HandSupport-v0
description: >-
  switch the right hand to support, release and lift the right foot by a growing height,
  balance on left foot + hand (thesis E10, contact switching). MCB survives 5-20 cm.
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
