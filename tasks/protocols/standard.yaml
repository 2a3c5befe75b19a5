# The leaderboard protocol: every category of full.yaml (all 20 ladders) at 3-5 levels
# per ladder that bracket the reference controllers' limits, 5 seeds each, the ladders'
# own episode lengths (4-5 s; stand and box lift 10 s, table push and table press 8 s,
# knee support 7.5 s, wall step 6.5 s, knee rest 13.8 s, hand support 13 s, stairs
# 24.3 s): 395 episodes, 2845 simulated seconds per policy.
# `wbc-bench evaluate --policy mcb --protocol standard --workers 1` took 405 s (6.7 min)
# on one core of a 2-core x86_64 machine. Add an entry here when a new ladder lands.
# Per ladder: MCB's falls in seeds 0-4 at each level (that run); pd_hold's first
# failed level (seed 0; stand: seeds 0-4); MCB-ACT where measured (seeds 0-4).
#   stand           nominal 0/5 | mass15_noise5 0/5 | mass19_noise20 5/5 | noise100 5/5
#                   pd_hold falls at mass15_noise5 and mass19_noise20, stands at noise100
#   push            J10 0/5 | J20 0/5 | J25 0/5 | J28 0/5 | J32 5/5; pd_hold from J25
#   platform_tilt   A2 0/5 | A8 0/5 | A20 0/5 | A25 5/5; pd_hold from A8
#   platform_transl D10 0/5 | D20 0/5 | D25 0/5 | D30 1/5 | D35 5/5; pd_hold from D25
#   slope           S00 0/5 | S05 0/5 | S12 0/5 | S15 5/5; pd_hold from S05
#   ridge           MU080 0/5 | MU060 0/5 | MU050 0/5 | MU040 0/5 | MU030 5/5; pd_hold from MU050
#   rough_terrain   H2 0/5 | H4 0/5 | H12 1/5 | H15 2/5; pd_hold from H4
#   compliant_mat   K0 0/5 | K5 0/5 | K10 0/5 | K15 2/5; pd_hold from K0
#   rocker          F0 0/5 | F5 0/5 | F20 0/5 | F25 5/5; pd_hold from F5
#   body_sway       G0 0/5 | G2 0/5 | G4 2/5 | G6 5/5; pd_hold from G0
#   box_lift        M25 0/5 | M40 0/5 | M50 4/5 | M55 5/5; pd_hold from M25; MCB-ACT M55 0/5
#   table_push      M10 0/5 | M40 0/5 | M60 0/5; pd_hold stands at every level
#   hand_support    P15 0/5 | P20 1/5 | P25 5/5 | P30 5/5; pd_hold from P25;
#                   MCB-ACT P25 1/5, P30 5/5
#   stairs          H05 0/5 | H10 1/5 | H15 4/5 | H20 5/5; pd_hold stands at every level
#   task_coupling   W05 0/5 | W10 0/5 | W15 0/5 | W20 5/5; pd_hold from W10; HMCB from W15
#   kneel           J10 0/5 | J20 0/5 | J25 5/5; pd_hold from J20; reference (HMCB
#                   "confined") J25 5/5; HMCB "CoM over Int" from J20
#   knee_support    S10 0/5 | S20 0/5 | S30 5/5 (the reach falls short); pd_hold (holds its
#                   posture, never reaches) from S10; reference (HMCB "confined") S30 4/5
#   knee_rest       K10 0/5 | K25 2/5 | K30 4/5; reference (HMCB "confined") K25 3/5;
#                   pd_hold (never puts the knee on the rest) fails every level
#   table_press     P09 | P15 | P20 | P25 (seeds 0, 1: MCB survives all four, the
#                   reference LIPM-MPC falls from P15); pd_hold does not press: fails all
#   wall_step       W05 | W10 | W12 | W14 (seeds 0, 1: the reference LI-MPC survives to
#                   W12, MCB to W10); pd_hold falls at W05
# Survival is all a category score counts: table_push does not separate policies that
# stand (MCB's hand compliance limits its push, pd_hold does not push), and on stairs
# and hand_support pd_hold, which holds its posture instead of climbing or lifting a
# foot, stands where MCB falls.
name: standard
description: leaderboard protocol - every category, 3-5 levels per ladder bracketing the reference controllers' limits, 5 seeds, the ladders' own episode lengths
settle_s: 0.2
bootstrap: {reps: 10000, seed: 0}
entries:
  - ladder: stand
    levels: [nominal, mass15_noise5, mass19_noise20, noise100]
    seeds: {start: 0, count: 5}
  - ladder: push
    levels: [J10, J20, J25, J28, J32]
    seeds: {start: 0, count: 5}
  - ladder: platform_tilt
    levels: [A2, A8, A20, A25]
    seeds: {start: 0, count: 5}
  - ladder: platform_translation
    levels: [D10, D20, D25, D30, D35]
    seeds: {start: 0, count: 5}
  - ladder: slope
    levels: [S00, S05, S12, S15]
    seeds: {start: 0, count: 5}
  - ladder: ridge
    levels: [MU080, MU060, MU050, MU040, MU030]
    seeds: {start: 0, count: 5}
  - ladder: rough_terrain
    levels: [H2, H4, H12, H15]
    seeds: {start: 0, count: 5}
  - ladder: compliant_mat
    levels: [K0, K5, K10, K15]
    seeds: {start: 0, count: 5}
  - ladder: rocker
    levels: [F0, F5, F20, F25]
    seeds: {start: 0, count: 5}
  - ladder: body_sway
    levels: [G0, G2, G4, G6]
    seeds: {start: 0, count: 5}
  - ladder: box_lift
    levels: [M25, M40, M50, M55]
    seeds: {start: 0, count: 5}
  - ladder: table_push
    levels: [M10, M40, M60]
    seeds: {start: 0, count: 5}
  - ladder: hand_support
    levels: [P15, P20, P25, P30]
    seeds: {start: 0, count: 5}
  - ladder: task_coupling
    levels: [W05, W10, W15, W20]
    seeds: {start: 0, count: 5}
  - ladder: kneel
    levels: [J10, J20, J25]
    seeds: {start: 0, count: 5}
  - ladder: knee_support
    levels: [S10, S20, S30]
    seeds: {start: 0, count: 5}
  - ladder: knee_rest
    levels: [K10, K25, K30]
    seeds: {start: 0, count: 5}
  - ladder: stairs
    levels: [H05, H10, H15, H20]
    seeds: {start: 0, count: 5}
  - ladder: table_press
    levels: [P09, P15, P20, P25]
    seeds: {start: 0, count: 5}
  - ladder: wall_step
    levels: [W05, W10, W12, W14]
    seeds: {start: 0, count: 5}
