env: wbc_bench/CompliantMat-v0
description: >-
  both feet on the default gym mats (tile-bed foam, E = 250 kPa, eta = 15 kPa s, 24 cm;
  static sink 1.8 cm) and a kick from the left (a lateral force on the torso towards -y,
  0.1 s at t = 1 s) of growing impulse; thesis E3 (Fig. 6.5), EUROBENCH compliant terrain.
  Measured, seed 0, 4 s episodes: pd_hold falls already without a kick (K0, at 1.8 s: its
  feet tilt over on the foam); MCB (estimated state) survives up to 10 N s (K7 = the E3
  reproduction: the left foot's f_z reaches 43 N, its command f_min = 50 N) and falls at
  15 N s (a sole rolls beyond max_foot_tilt = 40 deg at 1.7 s) and 20 N s (1.9 s).
parameter: kick_impulse
unit: N s
default_level: K0
common:
  episode_seconds: 4.0
  variant: both_feet
  kick_time: 1.0
  kick_duration: 0.1
levels:
  - name: K0
    value: 0.0
    kwargs: {kick_impulse: 0.0}
  - name: K3
    value: 3.0
    kwargs: {kick_impulse: 3.0}
  - name: K5
    value: 5.0
    kwargs: {kick_impulse: 5.0}
  - name: K7
    value: 7.0
    kwargs: {kick_impulse: 7.0}
  - name: K10
    value: 10.0
    kwargs: {kick_impulse: 10.0}
  - name: K15
    value: 15.0
    kwargs: {kick_impulse: 15.0}
  - name: K20
    value: 20.0
    kwargs: {kick_impulse: 20.0}
