env: wbc_bench/CompliantMat-v0
description: >-
  both feet on the default gym mats (Pasternak tile bed: foam columns with a shear layer,
  E = 70 kPa, eta = 15 kPa s, 24 cm; static sink 1.8 cm) and a kick from the left (a
  lateral force on the torso towards -y, 0.1 s at t = 1 s) of growing impulse; thesis E3
  (Fig. 6.5), EUROBENCH compliant terrain. Measured, seed 0, 4 s episodes:
  pd_hold falls already without a kick (K0, at 2.05 s: its feet tilt over on the foam);
  MCB (estimated state) survives K0-K5 (E3 = 6 N s: the left foot's commanded f_z at f_min
  = 50 N, measured down to 21 N), falls at K7 (3.1 s, a sole tilted beyond max_foot_tilt
  = 40 deg), survives K10 and falls at K15 (1.9 s) and K20 (1.4 s): between 7 and 15 N s
  the outcome depends on the seed (seeds 1, 2 survive 7 and 10 N s; seed 0 survives 8 and
  12 but not 9 N s). MCB-PC, the thesis controller for soft ground, scores below MCB here:
  with both feet on the mats the supports' mean twist (6.75) is the mats' own motion, so
  its group-motion law (6.93, empty tanks) lets the CoM setpoint ride with the kick
  (K5, seed 0: 1.8 / 3.9 / 5.4 cm towards -y at 0.15 / 0.4 / 0.65 s after it) instead of
  pushing back, and it falls at 2.1 s; in E6 the other foot stands on rigid ground and
  anchors that twist.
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
