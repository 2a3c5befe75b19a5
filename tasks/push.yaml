# Push-v0 ladder. Outcomes measured with seeds 0-3, 4 s episodes (torque mode, MCB with
# the estimated base state; pd_hold = joint PD + gravity compensation; exact friction,
# see envs/push.py):
#   level  impulse   MCB (seeds 0-3)                 pd_hold (seeds 0-3)
#   J10    10 N s    survives                         survives
#   J20    20 N s    survives                         survives
#   J25    25 N s    survives (default)               falls at 3.35-3.53 s
#   J28    28 N s    survives                         falls at 2.86-2.90 s
#   J32    32 N s    falls at 2.57-2.92 s             falls at 2.61-2.63 s
#   J35    35 N s    falls at 2.37-2.53 s             falls at 2.49-2.51 s
#   J45    45 N s    falls at 2.07-2.20 s             falls at 2.23-2.24 s
# MCB's threshold (bisected): 30.75 / 29.75 / 29.5 / 28.75 N s for seeds 0-3 (J28 and J32
# bracket it: a level at 30 N s would depend on the seed); pd_hold's 24.1-24.4.
env: wbc_bench/Push-v0
description: >-
  one forward push (+x) on the pelvis origin, rectangular force profile of 0.1 s at
  t = 1 s (EUROBENCH DYSTURBANCE / BenchBalance impulsive push). Seeds 0-3, 4 s: MCB falls
  between 28 and 32 N s, pd_hold between 20 and 25 N s (24.1-24.4 N s).
parameter: impulse
unit: N s
default_level: J25
common:
  episode_seconds: 4.0
  direction: 0.0
  push_time: 1.0
  duration: 0.1
  body: pelvis
levels:
  - name: J10
    value: 10.0
    kwargs: {impulse: 10.0}
  - name: J20
    value: 20.0
    kwargs: {impulse: 20.0}
  - name: J25
    value: 25.0
    kwargs: {impulse: 25.0}
  - name: J28
    value: 28.0
    kwargs: {impulse: 28.0}
  - name: J32
    value: 32.0
    kwargs: {impulse: 32.0}
  - name: J35
    value: 35.0
    kwargs: {impulse: 35.0}
  - name: J45
    value: 45.0
    kwargs: {impulse: 45.0}
