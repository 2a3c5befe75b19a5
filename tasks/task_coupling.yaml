# TaskCoupling-v0 ladder (thesis E12's scene): an unmodelled weight of growing mass hangs
# from each hand, released by a "human" at 1 s (in 50 ms); no feedforward: the controller
# bears it through its feedback alone. 5 s episodes; the task fails once a hand sinks
# 20 cm below its setpoint (``drop_height``). Measured with seed 0 (torque mode,
# estimated base state), largest hand sag / CoM error (cm):
#   level  per hand  MCB                  MCB-ACT              HMCB (CoM over Int)   pd_hold
#   W05     5 kg     survives, 9.1 / 2.4  survives, 9.6 / 4.1  survives, 10.8 / 4.2  survives, 5.3 / 7.4
#   W10    10 kg     survives, 14.2 / 5.4 survives             survives, 17.9 / 8.9  falls at 2.9 s
#   W15    15 kg     survives, 19.0 / 8.7 survives             drops at 2.0 s        falls
#   W20    20 kg     drops at 1.7 s       drops at 1.5 s       drops                 falls
#   W25    25 kg     drops                drops                drops                 falls
# The reference controllers' hand compliance (300 N/m, MCBGains.int_K) lets the hands sag
# under the load: the ladder measures how an interaction task bears a load it was not told
# about. pd_hold (torque mode: its gravity compensation knows no weights, legs 400 Nm/rad)
# tips forward from 10 kg; in pd mode (the env's PD, legs 3520 Nm/rad) it bears 20 kg per
# hand with the hands 6 cm low. E12 (scripts/reproduce.py E12) uses a stiffer hand
# compliance (3000 N/m) to study where the load's effect lands.
env: wbc_bench/TaskCoupling-v0
description: >-
  an unmodelled weight hung from each hand (5-25 kg per hand), released at 1 s, no
  feedforward (thesis E12's scene). MCB bears 15 kg per hand with its hands 19 cm low and
  drops 20 kg; pd_hold falls from 10 kg (seed 0).
parameter: hand_mass
unit: kg
default_level: W05
common:
  disturbance: weights
  step_time: 1.0
  release_seconds: 0.05
  episode_seconds: 5.0
levels:
  - name: W05
    value: 5.0
    kwargs: {hand_mass: 5.0}
  - name: W10
    value: 10.0
    kwargs: {hand_mass: 10.0}
  - name: W15
    value: 15.0
    kwargs: {hand_mass: 15.0}
  - name: W20
    value: 20.0
    kwargs: {hand_mass: 20.0}
  - name: W25
    value: 25.0
    kwargs: {hand_mass: 25.0}
