env: wbc_bench/BodySwayPlatform-v0
description: >-
  EUROBENCH body-sway referenced platform (the suite's open challenge, thesis ch. 10):
  the plate under both feet pitches by gain x the CoM's sway angle about the ankle axis
  (first-order servo, 0.05 s), after a 20 N s forward push on the torso at t = 1 s.
  Measured, seed 0, 4 s episodes: MCB (estimated state) survives gains up to 4 (peak
  plate tilt 3.0 / 6.2 / 13.1 deg at gains 1 / 2 / 4) and falls at gain 6 (2.6 s) and 10
  (2.4 s), when the plate reaches its 20 deg clamp; pd_hold falls at every level, the
  rigid plate (gain 0, push only) included (2.7 s), and faster the higher the gain
  (2.3 s at gain 1).
parameter: gain
unit: "-"
default_level: G1
common:
  episode_seconds: 4.0
  kick_impulse: 20.0
  kick_time: 1.0
levels:
  - name: G0
    value: 0.0
    kwargs: {gain: 0.0}
  - name: G1
    value: 1.0
    kwargs: {gain: 1.0}
  - name: G2
    value: 2.0
    kwargs: {gain: 2.0}
  - name: G4
    value: 4.0
    kwargs: {gain: 4.0}
  - name: G6
    value: 6.0
    kwargs: {gain: 6.0}
  - name: G10
    value: 10.0
    kwargs: {gain: 10.0}
