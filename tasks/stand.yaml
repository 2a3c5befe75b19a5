# Stand-v0 ladder: quiet stance; the level value is the sensor noise (x SENSOR_NOISE_STD,
# envs/base.py), the later levels add a model error: mass_scale scales every link mass
# of the simulated robot while the controllers keep the nominal model. Measured, seeds
# 0-4, 10 s episodes (torque mode, MCB with the estimated base state; pd_hold = joint PD
# + gravity compensation of the nominal model):
#   level           noise  mass   MCB                          pd_hold
#   nominal           0    1.0    survives                     survives
#   noisy             3    1.0    survives                     survives
#   noisy_heavy       3    1.1    survives                     survives
#   mass15_noise5     5    1.5    survives (CoM error 12 cm)   falls at 3.6-4.1 s
#   mass19_noise20   20    1.9    falls at 0.87-1.33 s         falls at 2.2-2.3 s
#   noise100        100    1.0    falls at 1.4-4.2 s           survives
# MCB's CoM sinks under the unmodelled weight (CoM error RMS 7.5 cm at mass 1.3 / noise
# 5, 15 cm at 1.6 / noise 10), but it stands at 1.6 (noise 10, 5 of 5 seeds), falls with
# 1 of 5 seeds at 1.7 (noise 10), 4 of 5 at 1.8 (noise 20) and all at 1.9; pd_hold stands
# at 1.4 (noise 5, 5 of 5) and falls from 1.5 (5 of 5). Sensor noise alone fells MCB (1 of
# 5 seeds at 40, 2 of 5 at 60, 5 of 5 at 100) while pd_hold, which reads only the joint
# positions and velocities and the IMU attitude, stands at 100.
# Joint friction (joint_friction_scale 20) and floor friction (ground_friction 0.05)
# fell neither (seed 0, 5 s). Measured with the loop of wbc_bench.scoring.evaluate's
# run_episode_task over these kwargs (`wbc-bench run wbc_bench/Stand-v0 --policy mcb
# --seconds 10 --env-kwarg mass_scale=1.5 --env-kwarg sensor_noise=5` for one episode).
env: wbc_bench/Stand-v0
description: >-
  quiet stance on rigid level ground under growing sensor noise and model error (link
  masses of the simulated robot scaled, the controllers keep the nominal model). Seeds
  0-4, 10 s: pd_hold falls from mass 1.5 (noise 5) and stands at 100 x sensor noise;
  MCB stands at mass 1.5, falls at mass 1.9 (noise 20) and at 100 x sensor noise.
parameter: sensor_noise
unit: x SENSOR_NOISE_STD
default_level: nominal
common:
  episode_seconds: 10.0
levels:
  - name: nominal
    value: 0.0
    kwargs: {sensor_noise: 0.0}
  - name: noisy
    value: 3.0
    kwargs: {sensor_noise: 3.0}
  - name: noisy_heavy
    value: 3.0
    kwargs: {sensor_noise: 3.0, mass_scale: 1.1}
  - name: mass15_noise5
    value: 5.0
    kwargs: {sensor_noise: 5.0, mass_scale: 1.5}
  - name: mass19_noise20
    value: 20.0
    kwargs: {sensor_noise: 20.0, mass_scale: 1.9}
  - name: noise100
    value: 100.0
    kwargs: {sensor_noise: 100.0}
