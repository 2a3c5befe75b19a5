# TablePress-v0 ladder (thesis E16 and beyond): both hands' setpoints move the press depth
# into a fixed table in 1 s, hold 5 s and move back; the lower body balances against the
# table's reaction. A policy whose hands press with less than 10 N in total over the hold
# fails (it stands without doing the task). 8 s episodes.
# Measured with seeds 0 and 1 (torque mode, estimated base state):
#   level  depth   MCB                      LIPM-MPC (reference)      pd_hold
#   P05     5 cm   -                        -                         fails the press check
#   P09     9 cm   survives                 survives                  fails the press check
#   P15    15 cm   survives                 seed 1 falls at 5.4 s     (stands, does not press)
#   P20    20 cm   survives                 falls at 4.3-5.1 s
#   P25    25 cm   survives                 -
#   P30    30 cm   seed 0 falls at 2.3 s    falls at 2.9-3.0 s
# MCB distributes the hands' commanded wrenches in its cQP; LIPM-MPC's lower body knows the
# hands' forces only through the observer's estimate and moves its CoM by the ZMP loop.
env: wbc_bench/TablePress-v0
description: >-
  both hands pressed into a fixed table by a growing depth of their setpoints (thesis E16:
  9 cm), held 5 s: the lower body balances against the reaction. MCB survives 25 cm,
  LIPM-MPC 9 cm (seeds 0, 1); standing without pressing fails.
parameter: press_depth
unit: m
default_level: P09
levels:
  - name: P05
    value: 0.05
    kwargs: {press_depth: 0.05}
  - name: P09
    value: 0.09
    kwargs: {press_depth: 0.09}
  - name: P15
    value: 0.15
    kwargs: {press_depth: 0.15}
  - name: P20
    value: 0.20
    kwargs: {press_depth: 0.20}
  - name: P25
    value: 0.25
    kwargs: {press_depth: 0.25}
  - name: P30
    value: 0.30
    kwargs: {press_depth: 0.30}
