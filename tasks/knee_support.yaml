# KneeSupport-v0 ladder (thesis E13): the knees (point contacts) against rests in front of
# the shins from 1.5 s, then the CoM setpoint moves com_shift forwards in 3 s (the hands
# 5 cm further); 7.5 s episodes; the soles end 13 cm ahead of the ankles. A CoM more than
# 5 cm behind its setpoint at the end is a failure (the reach was not made). Measured with
# seed 0 (torque mode, estimated base state), the CoM at the end / knee forces:
#   level  shift    MCB                         HMCB ("confined")
#   S10    10 cm    11.7 cm, 77 / 55 N          -
#   S20    20 cm    21.7 cm, 94 / 93 N          21.6 cm, 82 / 90 N (feet CoP at the toes)
#   S25    25 cm    23.0 cm, 177 / 72 N         -
#   S30    30 cm    24.4 cm: 7 cm short, fails  -
# pd_hold holds its posture and never reaches (fails every level); without the rests
# (knee_support=False) MCB falls from S15 (the CoM leaves the feet's polygon).
env: wbc_bench/KneeSupport-v0
description: >-
  lean on knee rests (the knees as point contacts) to move the CoM forwards beyond the
  feet (thesis E13). MCB reaches 21.7 cm with a 20 cm shift (8.7 cm beyond the soles,
  knees ~94 N) and falls short at 30 cm (seed 0).
parameter: com_shift
unit: m
default_level: S20
common:
  episode_seconds: 7.5
levels:
  - name: S10
    value: 0.10
    kwargs: {com_shift: 0.10}
  - name: S15
    value: 0.15
    kwargs: {com_shift: 0.15}
  - name: S20
    value: 0.20
    kwargs: {com_shift: 0.20}
  - name: S25
    value: 0.25
    kwargs: {com_shift: 0.25}
  - name: S30
    value: 0.30
    kwargs: {com_shift: 0.30}
