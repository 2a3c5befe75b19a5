# Ridge-v0 ladder. Outcomes measured with seed 0, 4 s episodes (plates inclined 30 deg;
# exact friction: elliptic cones, impratio 100; see envs/stance.py):
#   level  friction  MCB                  pd_hold
#   MU080  0.8       survives             survives
#   MU060  0.6       survives             survives
#   MU050  0.5       survives (default)   falls at 0.98 s (its feet slip down)
#   MU040  0.4       survives             falls at 0.74 s
#   MU030  0.3       falls at 0.40 s      falls at 0.27 s
#   MU025  0.25      falls at 0.34 s      falls at 0.26 s
# A vertical force per foot needs mu >= tan 30 deg = 0.577; MCB presses the feet
# outwards (~70 N squeeze at MU050) and keeps |f_t|/f_n = 0.354 (its model's
# mu / sqrt 2), so it holds while the plates' friction exceeds 0.354. At 0.5 friction
# MCB also survives 35, 40 and 45 deg.
env: wbc_bench/Ridge-v0
description: >-
  feet on two plates inclined 30 deg inwards with decreasing friction: below
  mu = tan 30 deg = 0.577 a vertical support force per foot slips, the robot must press
  its feet outwards (internal stress, thesis Fig. 3.3). Seed 0, 4 s: pd_hold falls from
  mu = 0.5; MCB (which keeps |f_t|/f_n <= 0.354) survives down to mu = 0.4 and falls at
  mu = 0.3.
parameter: friction
unit: "-"
default_level: MU050
common:
  episode_seconds: 4.0
  angle: 30.0
levels:
  - name: MU080
    value: 0.8
    kwargs: {friction: 0.8}
  - name: MU060
    value: 0.6
    kwargs: {friction: 0.6}
  - name: MU050
    value: 0.5
    kwargs: {friction: 0.5}
  - name: MU040
    value: 0.4
    kwargs: {friction: 0.4}
  - name: MU030
    value: 0.3
    kwargs: {friction: 0.3}
  - name: MU025
    value: 0.25
    kwargs: {friction: 0.25}
