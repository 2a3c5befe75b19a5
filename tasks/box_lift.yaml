# BoxLift-v0 ladder (handover mode, thesis E8): box mass, the human's support ramps from
# the box weight to 0 over 3.3-6.5 s, 10 s episodes; the load reaches the hands as their
# F_def (Table 6.2). Measured with seed 0 (torque mode, estimated base state); the feet's
# combined CoP x at the end (toe edge at +0.13 m):
#   level  mass    MCB               MCB-ACT
#   M25    25 kg   survives, +0.092  survives, +0.034
#   M30    30 kg   survives, +0.102  survives, +0.037
#   M40    40 kg   survives, +0.118  survives, +0.038
#   M50    50 kg   survives, +0.134  survives, +0.057
#   M55    55 kg   fails at 8.3 s    survives (the box sags 9.2 cm)
#   M60    60 kg   fails at 7.8 s    survives (sags 8.8 cm)
# MCB's CoP is at the toe edge at 50 kg; from 55 kg its arms give way and the box sinks:
# the env ends the episode as a failure once the box is 10 cm low (``drop_height``).
# MCB-ACT leans back instead (its CoP stays within 6 cm); from 55 kg its arms are at
# their limit too (elbows at 40 Nm), so the top levels test the arms as much as the
# balance. The box does not collide with the forearms (envs/thesis_scenes.py): their
# penetration contacts would carry part of the load (MCB would "hold" 57.5 kg).
# pd_hold falls at M25 (6.2 s), M50 (4.8 s) and M55 (4.7 s; seed 0).
env: wbc_bench/BoxLift-v0
description: >-
  a box of growing mass handed into both hands (thesis E8: 25 kg; EUROBENCH bearing
  weight). MCB and MCB-ACT survive up to 50 kg; MCB's feet CoP reaches the toe edge
  (13.4 cm) at 50 kg, MCB-ACT's stays at 5.7 cm; from 55 kg MCB drops the box (it sags
  10 cm: failure), MCB-ACT holds it with a 9 cm sag.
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
  - name: M55
    value: 55.0
    kwargs: {box_mass: 55.0}
  - name: M60
    value: 60.0
    kwargs: {box_mass: 60.0}
