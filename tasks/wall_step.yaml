# WallStep-v0 ladder (thesis E17 and beyond; anticipative balancing): both hands on a wall,
# the CoM reference steps forwards by the level's size at 1 s, the hip pitch 5 deg at
# 3.5 s; the reference is previewed through the plan interface (and in the observation
# key com_target). A policy whose CoM or hip orientation is off the reference by more
# than 2 cm / 3 deg over the last 0.5 s fails (it stands without following). 6.5 s episodes.
# Measured with seeds 0 and 1 (torque mode, estimated base state):
#   level  step    LI-MPC (reference)        MCB
#   W05     5 cm   passes (CoM 0.4 cm off)   passes (0.7 cm off)
#   W10    10 cm   passes (0.5-0.6 cm)       seed 0 fails the check (2.2 cm), seed 1 1.3 cm
#   W12    12 cm   passes (0.6-0.7 cm)       seed 0 falls at 3.8 s, seed 1 1.6 cm
#   W14    14 cm   falls at 4.5-5.6 s        seed 0 falls at 1.7 s
#   W16    16 cm   falls at 3.1-3.2 s        falls at 1.6-1.7 s
# MCB regulates each new setpoint (a jump of the CoM compliance's force) and ends farther
# from it the larger the step (the hands' load); LI-MPC starts accelerating when the step
# enters its 0.5 s horizon. pd_hold falls at W05 (0.9 s).
env: wbc_bench/WallStep-v0
description: >-
  hands (point contacts) on a wall, the CoM reference stepping forwards by a growing size
  and the hip pitch by 5 deg, previewed (thesis E17: 5 cm). LI-MPC survives 12 cm, MCB
  10 cm (seeds 0, 1); standing without following fails.
parameter: com_step
unit: m
default_level: W05
levels:
  - name: W00
    value: 0.0
    kwargs: {com_step: 0.0}
  - name: W05
    value: 0.05
    kwargs: {com_step: 0.05}
  - name: W08
    value: 0.08
    kwargs: {com_step: 0.08}
  - name: W10
    value: 0.10
    kwargs: {com_step: 0.10}
  - name: W12
    value: 0.12
    kwargs: {com_step: 0.12}
  - name: W14
    value: 0.14
    kwargs: {com_step: 0.14}
  - name: W16
    value: 0.16
    kwargs: {com_step: 0.16}
