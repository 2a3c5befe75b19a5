env: wbc_bench/Rocker-v0
description: >-
  thesis E5 (Fig. 6.10): the left foot on a rocker board hinged 30 cm behind the left
  sole site, flipped twice by a driven raised-cosine profile (1.5 s per flip, 0.5 s
  pause, from t = 0.5 s) of growing amplitude, the right foot on a rigid pedestal; the
  left sole rises 0.30 sin(flip_angle) (E5: 10.8 deg = 5.6 cm, the thesis' foot
  amplitude). EUROBENCH seesaw. Measured, seed 0, 4.5 s episodes: pd_hold survives the
  held board (F0) and falls from 5 deg (2.6 cm) on; MCB (estimated state) survives up to
  20 deg (10.3 cm) and falls at 25 deg (12.7 cm, at 2.7 s) and 30 deg (15 cm, at 2.3 s).
  The env's default (passive board under the left sole) is not a level here: MCB rocks
  it onto its 15 deg stop within 0.25 s and stands; pd_hold topples.
parameter: flip_angle
unit: deg
default_level: E5
common:
  episode_seconds: 4.5
  variant: left_foot
  drive: flip
  pivot_offset: -0.30
  max_angle: 30.0
  flip_duration: 1.5
  flip_pause: 0.5
  flip_start: 0.5
  flips: 2
levels:
  - name: F0
    value: 0.0
    kwargs: {flip_angle: 0.0}
  - name: F5
    value: 5.0
    kwargs: {flip_angle: 5.0}
  - name: E5
    value: 10.8
    kwargs: {flip_angle: 10.8}
  - name: F15
    value: 15.0
    kwargs: {flip_angle: 15.0}
  - name: F20
    value: 20.0
    kwargs: {flip_angle: 20.0}
  - name: F25
    value: 25.0
    kwargs: {flip_angle: 25.0}
  - name: F30
    value: 30.0
    kwargs: {flip_angle: 30.0}
