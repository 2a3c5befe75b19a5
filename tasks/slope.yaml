# Slope-v0 ladder. Outcomes measured with seed 0, 4 s episodes (ground_friction 1.0):
#   level  angle    MCB                  pd_hold
#   S5      5 deg   survives             survives
#   S10    10 deg   survives (default)   survives
#   S15    15 deg   survives             survives
#   S20    20 deg   survives             survives
#   S22    22 deg   falls at 1.29 s      survives
#   S25    25 deg   falls at 1.12 s      survives
# pd_hold survives every level (also 30 and 36 deg): it is a stiff joint PD holding the
# slope posture, whose CoM stays above the feet, and the plane's friction (1.0) holds
# its feet. This ladder does NOT discriminate pd_hold from MCB; it measures the limit
# of MCB's contact model (inscribed friction pyramid, mu / sqrt 2 = 0.354 with mu = 0.5:
# atan 0.354 = 19.5 deg). Facing downhill MCB already falls at 20 deg.
env: wbc_bench/Slope-v0
description: >-
  quiet stance facing uphill on a rigid inclined plane (ground_friction 1.0). Seed 0,
  4 s: MCB survives 20 deg and falls at 22 deg (its friction pyramid mu / sqrt 2 = 0.354
  makes its wrench QP infeasible beyond 19.5 deg); pd_hold survives every level, so
  the ladder does not discriminate pd_hold from MCB.
parameter: angle
unit: deg
default_level: S10
common:
  episode_seconds: 4.0
  direction: 0.0
levels:
  - name: S5
    value: 5.0
    kwargs: {angle: 5.0}
  - name: S10
    value: 10.0
    kwargs: {angle: 10.0}
  - name: S15
    value: 15.0
    kwargs: {angle: 15.0}
  - name: S20
    value: 20.0
    kwargs: {angle: 20.0}
  - name: S22
    value: 22.0
    kwargs: {angle: 22.0}
  - name: S25
    value: 25.0
    kwargs: {angle: 25.0}
