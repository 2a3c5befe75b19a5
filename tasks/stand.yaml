env: wbc_bench/Stand-v0
description: quiet stance on rigid level ground under growing sensor noise and model error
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
