# Push-v0 ladder. Outcomes measured with seed 0, 4 s episodes (torque mode, MCB with
# the estimated base state; pd_hold = joint PD + gravity compensation):
#   level  impulse   MCB                  pd_hold
#   J10    10 N s    survives             survives
#   J20    20 N s    survives             survives
#   J25    25 N s    survives (default)   falls at 3.37 s
#   J30    30 N s    survives             falls at 2.71 s
#   J35    35 N s    falls at 2.45 s      falls at 2.48 s
#   J45    45 N s    falls at 2.12 s      falls at 2.22 s
env: wbc_bench/Push-v0
description: >-
  one forward push (+x) on the pelvis origin, rectangular force profile of 0.1 s at
  t = 1 s (EUROBENCH DYSTURBANCE / BenchBalance impulsive push). Seed 0, 4 s: MCB falls
  between 30 and 35 N s, pd_hold between 20 and 25 N s (22 N s survived).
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
  - name: J30
    value: 30.0
    kwargs: {impulse: 30.0}
  - name: J35
    value: 35.0
    kwargs: {impulse: 35.0}
  - name: J45
    value: 45.0
    kwargs: {impulse: 45.0}
