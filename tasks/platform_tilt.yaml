# PlatformTilt-v0 ladder. Outcomes measured with seed 0, 4 s episodes (exact friction:
# elliptic cones, impratio 100; see envs/stance.py):
#   level  amplitude  MCB                  pd_hold
#   A2      2 deg     survives             survives
#   A4      4 deg     survives (default)   falls at 3.43 s
#   A8      8 deg     survives             falls at 2.98 s
#   A12    12 deg     survives             falls at 2.43 s
#   A20    20 deg     survives             falls at 2.04 s
#   A25    25 deg     falls at 3.12 s      falls at 1.91 s
# (pd_hold also falls at 3 deg; MCB also survives 20 deg at 2 Hz and a sudden 15 deg
# step, and falls after a sudden 20 deg step: a static tilt beyond its friction model.)
env: wbc_bench/PlatformTilt-v0
description: >-
  sinusoidal pitch tilt of the platform under both feet, 0.5 Hz, smooth 1 s amplitude
  fade-in from t = 0.5 s, hinge in the sole plane (EUROBENCH BEAT / COMTEST sinusoidal
  surface tilt). Seed 0, 4 s: pd_hold falls from 3 deg; MCB survives up to 20 deg and
  falls at 25 deg, where the tilt near the peaks exceeds the static-friction limit of
  its contact model, atan(0.5 / sqrt 2) = 19.5 deg.
parameter: amplitude
unit: deg
default_level: A4
common:
  episode_seconds: 4.0
  axis: pitch
  profile: sine
  frequency: 0.5
  start_time: 0.5
  fade_in: 1.0
levels:
  - name: A2
    value: 2.0
    kwargs: {amplitude: 2.0}
  - name: A4
    value: 4.0
    kwargs: {amplitude: 4.0}
  - name: A8
    value: 8.0
    kwargs: {amplitude: 8.0}
  - name: A12
    value: 12.0
    kwargs: {amplitude: 12.0}
  - name: A20
    value: 20.0
    kwargs: {amplitude: 20.0}
  - name: A25
    value: 25.0
    kwargs: {amplitude: 25.0}
