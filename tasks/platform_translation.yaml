# PlatformTranslation-v0 ladder. Outcomes measured with seed 0, 4 s episodes (exact
# friction: elliptic cones, impratio 100; see envs/stance.py):
#   level  displacement  peak accel.   MCB                  pd_hold
#   D10    0.10 m        0.58 m/s^2    survives             survives
#   D20    0.20 m        1.15 m/s^2    survives             survives
#   D25    0.25 m        1.44 m/s^2    survives             falls at 2.47 s
#   D30    0.30 m        1.73 m/s^2    survives (default)   falls at 2.16 s
#   D35    0.35 m        2.02 m/s^2    falls at 2.05 s      falls at 1.99 s
#   D40    0.40 m        2.31 m/s^2    falls at 1.96 s      falls at 1.88 s
# (D30 with MCB also survives with seeds 1 and 2.) Sinusoids are not in this ladder: at
# 1 Hz MCB falls at 0.1 m amplitude while pd_hold survives 0.08 m (falls at 0.12 m),
# since MCB's CoM compliance resonates at 0.82 Hz (see the env docstring).
env: wbc_bench/PlatformTranslation-v0
description: >-
  sudden forward (+x) translation of the platform under both feet: a minimum-jerk step
  of the given displacement in 1 s from t = 0.5 s, peak acceleration 5.77 A / T^2
  (EUROBENCH BEAT / COMTEST surface translation). Seed 0, 4 s: pd_hold falls from
  0.25 m, MCB survives 0.3 m and falls at 0.35 m.
parameter: amplitude
unit: m
default_level: D30
common:
  episode_seconds: 4.0
  direction: 0.0
  profile: step
  duration: 1.0
  start_time: 0.5
levels:
  - name: D10
    value: 0.1
    kwargs: {amplitude: 0.1}
  - name: D20
    value: 0.2
    kwargs: {amplitude: 0.2}
  - name: D25
    value: 0.25
    kwargs: {amplitude: 0.25}
  - name: D30
    value: 0.3
    kwargs: {amplitude: 0.3}
  - name: D35
    value: 0.35
    kwargs: {amplitude: 0.35}
  - name: D40
    value: 0.4
    kwargs: {amplitude: 0.4}
