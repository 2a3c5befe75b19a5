# RoughTerrain-v0 ladder. Outcomes measured with seed 0, 4 s episodes (10 cm blocks):
#   level  max height  MCB                  pd_hold
#   H1      1 cm       survives             survives
#   H2      2 cm       survives             survives
#   H4      4 cm       survives (default)   falls at 1.98 s (also at 3 cm: 2.32 s)
#   H6      6 cm       survives             falls at 1.68 s
#   H10    10 cm       survives             falls at 1.49 s
#   H12    12 cm       survives             falls at 1.44 s
#   H15    15 cm       falls at 1.11 s      falls at 1.39 s
# With 5 cm blocks MCB survives up to 20 cm (the top few of the ~15 blocks under a sole
# have similar heights, so a foot rests on several); with 30 cm blocks too (each foot
# rests on one or two blocks and tips onto the lower one, by up to 12 deg).
env: wbc_bench/RoughTerrain-v0
description: >-
  stance on 10 cm x 10 cm blocks of random height U[0, max_height], resampled with the
  env RNG at every reset; each foot starts on the highest block under its sole. Seed 0,
  4 s: pd_hold falls from 3 cm, MCB survives 12 cm and falls at 15 cm.
parameter: max_height
unit: m
default_level: H4
common:
  episode_seconds: 4.0
  block_size: 0.1
  patch_size: 0.6
levels:
  - name: H1
    value: 0.01
    kwargs: {max_height: 0.01}
  - name: H2
    value: 0.02
    kwargs: {max_height: 0.02}
  - name: H4
    value: 0.04
    kwargs: {max_height: 0.04}
  - name: H6
    value: 0.06
    kwargs: {max_height: 0.06}
  - name: H10
    value: 0.1
    kwargs: {max_height: 0.1}
  - name: H12
    value: 0.12
    kwargs: {max_height: 0.12}
  - name: H15
    value: 0.15
    kwargs: {max_height: 0.15}
