# SAC on wbc_bench/Push-v0 in pd mode (50 Hz joint-target offsets). One env (off-policy,
# one gradient step per env step, taken 4 at a time: ~70 agent steps/s on one core of this
# machine, the budget takes ~50 min; wbc-bench train --resume continues a run from its latest checkpoint).
algo: sac
env: wbc_bench/Push-v0
description: SAC (gSDE), pd mode 50 Hz, pushes of 25 N s from random directions, VecNormalize
env_kwargs:
  control: pd            # joint targets q_nom + a s (s: each joint's torque authority), env PD at 1 kHz
  flat_obs: true
  obs_dtype: float32     # float32 observations (cast from the float64 sensors)
  info_level: minimal
  ctrl_cost_weight: 0.1  # reward: -0.1/s x mean a^2 ...
  action_rate_cost_weight: 1.0  # ... and -1/s x mean (a - a_prev)^2
  direction: null       # push direction uniform in [0, 360) deg per episode (env RNG); 25 N s, 0.1 s, at t = 1 s
n_envs: 1
vec_env: dummy
n_timesteps: 200000      # default budget in agent steps (= 4000 s simulated)
normalize:
  norm_obs: true
  norm_reward: true      # SB3 stores raw rewards in the replay buffer and normalizes when sampling
  clip_obs: 10.0
  clip_reward: 10.0
policy_kwargs:
  net_arch: [128, 128]   # actor and each of the 2 critics (256x256 would be ~4.5 MB and 3x slower here)
  activation_fn: relu
  log_std_init: -3.0     # gSDE: initial exploration std 0.05 of the action unit (a zero action stands)
hyperparams:
  learning_rate: 3.0e-4
  buffer_size: 300000    # agent steps kept (saved with the periodic checkpoints, not with the model)
  learning_starts: 1000  # actions of the initial policy (gSDE noise) before learning
  use_sde: true          # state-dependent exploration (gSDE), also during warm-up: uniform
  use_sde_at_warmup: true  # random actions at full authority fall within 1-2 s
  sde_sample_freq: 8     # new noise matrix every 8 agent steps (0.16 s)
  batch_size: 128
  tau: 0.005             # target network Polyak factor
  gamma: 0.99
  train_freq: 4          # every 4 env steps ...
  gradient_steps: 4      # ... 4 gradient steps: one per env step, in 1/4 of SB3's train() calls (1.6x faster here)
  ent_coef: auto         # entropy temperature tuned to target_entropy = -25
eval:
  freq: 10000
  n_episodes: 3
  seed: 1000
checkpoint_freq: 25000   # periodic checkpoints (model, VecNormalize, replay buffer) under <run>/checkpoints/
torch_threads: 1
