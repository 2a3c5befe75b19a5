# PPO on wbc_bench/Push-v0 in pd mode (50 Hz joint-target offsets, 20 physics steps of
# 1 ms per action). Documented values; the budget is small on this machine (2 shared CPU
# cores): see baselines/checkpoints/*/metadata.json for what a run actually used.
algo: ppo
env: wbc_bench/Push-v0
description: PPO, pd mode 50 Hz, pushes of 25 N s from random directions, VecNormalize
env_kwargs:
  control: pd            # joint targets q_nom + a s, s = torque authority per joint (env PD at 1 kHz)
  flat_obs: true         # one Box(101): encoders, velocities, joint torques, IMU, ankle F/T
  obs_dtype: float32     # float32 observations (cast from the float64 sensors)
  info_level: minimal    # training needs no contact wrenches/CoP in info (faster steps)
  ctrl_cost_weight: 0.1  # reward: -0.1/s x mean a^2 ...
  action_rate_cost_weight: 1.0  # ... and -1/s x mean (a - a_prev)^2: no chatter at the torque limits
  direction: null       # push direction uniform in [0, 360) deg per episode (env RNG); 25 N s, 0.1 s, at t = 1 s
n_envs: 4                # parallel envs (SubprocVecEnv), env i seeded seed + i
vec_env: subproc
n_timesteps: 262144      # default budget in agent steps (128 updates, = 5243 s simulated; ~18 min on 2 cores); --timesteps overrides
                         # (1048576 steps, seed 0: push ladder kept, standard protocol IQM 0.130 vs 0.460: it specialises)
normalize:               # VecNormalize, saved as vecnormalize.pkl next to the model
  norm_obs: true         # running mean/std of each observation entry
  norm_reward: true      # rewards are per step x dt (<= 0.06 per step): normalize their scale
  clip_obs: 10.0
  clip_reward: 10.0
policy_kwargs:
  net_arch: {pi: [256, 256], vf: [256, 256]}   # separate actor and critic MLPs
  activation_fn: tanh
  log_std_init: -1.0     # initial action std 0.37 of each joint's authority (0.37 tau_max at rest)
  ortho_init: true
hyperparams:
  learning_rate: 3.0e-4
  n_steps: 512           # per env: 4 x 512 = 2048 steps (41 s simulated) per update
  batch_size: 256        # minibatch size (divides 2048)
  n_epochs: 10           # passes over each rollout
  gamma: 0.99            # horizon ~100 agent steps = 2 s of balancing
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
eval:                    # PI evaluation callback (wbc_bench.scoring.ScoreWrapper)
  freq: 25000            # env steps between evaluations (and one at the end)
  n_episodes: 3          # seeds 1000, 1001, 1002: full 10 s episodes
  seed: 1000
checkpoint_freq: 50000   # periodic checkpoints under <run>/checkpoints/ (wbc-bench train --resume continues from the latest)
torch_threads: 1         # learner threads (the env processes use the other core)
