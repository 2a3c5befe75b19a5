# TablePush-v0 ladder (thesis E9): table mass at friction 0.35, hand setpoints +25 cm in
# 4 s from t = 1 s, 8 s episodes. Measured with seed 0 (torque mode, MCB with the
# estimated base state): MCB stands at every level; the table moves
#   level  mass   static friction   MCB: table displacement (of 25 cm)
#   M10    10 kg   34 N              16.3 cm
#   M25    25 kg   86 N              11.3 cm
#   M40    40 kg  137 N               0.3 cm (default; the thesis' hand forces: 80 + 61 N)
# MCB's hand compliance (300 N/m) and its fixed CoM setpoint limit the push; the thesis'
# MCB-ACT leans 16.8 cm forward instead (not implemented yet, issue [G]). Score by
# info["table_displacement"] (and survival).
# Survival alone does not separate policies here: at M60 (60 kg) MCB stands too, and
# pd_hold, which holds its posture and does not push, stands at M10, M40 and M60 (seed 0;
# the category score counts falls only).
env: wbc_bench/TablePush-v0
description: >-
  push a table (mass ladder, friction 0.35) 25 cm forward with both hands (thesis E9,
  EUROBENCH high-force interaction). MCB survives every level; it moves the 10 kg table
  16 cm and the 40 kg one 0.3 cm (seed 0).
parameter: table_mass
unit: kg
default_level: M40
common:
  table_friction: 0.35
  push_distance: 0.25
  push_seconds: 4.0
  start_seconds: 1.0
  episode_seconds: 8.0
levels:
  - name: M10
    value: 10.0
    kwargs: {table_mass: 10.0}
  - name: M25
    value: 25.0
    kwargs: {table_mass: 25.0}
  - name: M40
    value: 40.0
    kwargs: {table_mass: 40.0}
  - name: M60
    value: 60.0
    kwargs: {table_mass: 60.0}
