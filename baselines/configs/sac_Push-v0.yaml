# SAC on wbc_bench/Push-v0 in pd mode (50 Hz joint-target offsets). One env (off-policy,
# one gradient step per env step). The budget is small on this machine (2 shared CPU
# cores): see baselines/checkpoints/*/metadata.json for what a run actually used.
algo: sac
env: wbc_bench/Push-v0
description: SAC, pd mode 50 Hz, pushes of 25 N s from random directions, VecNormalize
env_kwargs:
  control: pd            # joint targets q_nom + a s (s: each joint's torque authority), env PD at 1 kHz
  flat_obs: true
  obs_dtype: float32     # float32 observations (cast from the float64 sensors)
  info_level: minimal
  direction: null       # push direction uniform in [0, 360) deg per episode (env RNG); 25 N s, 0.1 s, at t = 1 s
n_envs: 1
vec_env: dummy
n_timesteps: 50000       # default budget in agent steps (= 1000 s simulated)
normalize:
  norm_obs: true
  norm_reward: true      # SB3 stores raw rewards in the replay buffer and normalizes when sampling
  clip_obs: 10.0
  clip_reward: 10.0
policy_kwargs:
  net_arch: [128, 128]   # actor and each of the 2 critics (256x256 would be ~4.5 MB and 3x slower here)
  activation_fn: relu
hyperparams:
  learning_rate: 3.0e-4
  buffer_size: 300000    # agent steps kept (not saved with the checkpoint)
  learning_starts: 1000  # uniform-random actions before learning
  batch_size: 128
  tau: 0.005             # target network Polyak factor
  gamma: 0.99
  train_freq: 1          # one update per env step ...
  gradient_steps: 1      # ... of one gradient step
  ent_coef: auto         # entropy temperature tuned to target_entropy = -25
eval:
  freq: 10000
  n_episodes: 3
  seed: 1000
checkpoint_freq: 0
torch_threads: 1
