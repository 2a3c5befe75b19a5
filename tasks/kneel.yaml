# Kneel-v0 ladder (thesis E15): balance on both knee pads on a bench, feet in the air, a
# 0.1 s push forwards on the backpack (the torso 30 cm above the waist) at 1 s; 4 s
# episodes. Measured with seed 0 (torque mode, estimated base state anchored on the knee
# pads): MCB and HMCB ("confined" hierarchy, the thesis' E15 controller) survive 20 N s
# and fall at 25 N s (seeds 0-4 of the standard protocol; forwards or backwards alike,
# seed 0); each knee pad's CoP then spans its full 18 cm (+-9 cm, thesis: "the full
# range of admissible CoP locations"); HMCB "CoM over Int" falls from 20 N s; pd_hold
# survives 10 N s and falls at 20 N s.
env: wbc_bench/Kneel-v0
description: >-
  balance solely on both knees (3 x 18 cm pads) on a bench, pushed forwards on the
  backpack (thesis E15). MCB survives 20 N s and falls at 25 N s; pd_hold survives
  10 N s and falls at 20 N s (seed 0).
parameter: push_impulse
unit: N s
default_level: J10
common:
  push_direction: 0.0
  push_time: 1.0
  push_duration: 0.1
  episode_seconds: 4.0
levels:
  - name: J00
    value: 0.0
    kwargs: {push_impulse: 0.0}
  - name: J05
    value: 5.0
    kwargs: {push_impulse: 5.0}
  - name: J10
    value: 10.0
    kwargs: {push_impulse: 10.0}
  - name: J15
    value: 15.0
    kwargs: {push_impulse: 15.0}
  - name: J20
    value: 20.0
    kwargs: {push_impulse: 20.0}
  - name: J25
    value: 25.0
    kwargs: {push_impulse: 25.0}
  - name: J30
    value: 30.0
    kwargs: {push_impulse: 30.0}
