# BoxLift-v0 ladder (handover mode, thesis E8): box mass, the human's support ramps from
# the box weight to 0 over 3.3-6.5 s, 10 s episodes; the load reaches the hands as their
# F_def (Table 6.2). Measured with seed 0 (torque mode, estimated base state); the feet's
# combined CoP x at the end (toe edge at +0.13 m):
#   level  mass    MCB               MCB-ACT
#   M25    25 kg   survives, +0.09   survives, +0.07
#   M30    30 kg   survives, +0.10   survives, +0.075
#   M40    40 kg   survives, +0.12   survives, +0.08
#   M50    50 kg   survives, +0.127  survives, +0.086
#   M60    60 kg   fails at 9.6 s    survives (box 0.9 cm low at most)
# MCB's CoP is at the toe edge at 50 kg; at 60 kg its arms give way and the box sags onto
# its thighs: the env ends the episode as a failure once the box is 10 cm low
# (``drop_height``). MCB-ACT leans back (-3.9 cm at 25 kg) instead. From ~57 kg both
# controllers' elbows are at their 40 Nm torque limit: the top level tests the arms as
# much as the balance.
env: wbc_bench/BoxLift-v0
description: >-
  a box of growing mass handed into both hands (thesis E8: 25 kg; EUROBENCH bearing
  weight). MCB and MCB-ACT survive up to 50 kg; MCB's feet CoP reaches the toe edge
  (12.7 cm) at 50 kg, MCB-ACT's stays at 8.6 cm; at 60 kg MCB drops the box (it sags
  10 cm: failure), MCB-ACT holds it.
parameter: box_mass
unit: kg
default_level: M25
common:
  mode: handover
  handover_start: 3.3
  handover_end: 6.5
  episode_seconds: 10.0
levels:
  - name: M25
    value: 25.0
    kwargs: {box_mass: 25.0}
  - name: M30
    value: 30.0
    kwargs: {box_mass: 30.0}
  - name: M40
    value: 40.0
    kwargs: {box_mass: 40.0}
  - name: M50
    value: 50.0
    kwargs: {box_mass: 50.0}
  - name: M60
    value: 60.0
    kwargs: {box_mass: 60.0}
