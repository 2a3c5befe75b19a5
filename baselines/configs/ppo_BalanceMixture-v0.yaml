# PPO on wbc_bench/BalanceMixture-v0 in pd mode: each episode one of the standing-balance
# category envs (baselines/mixture.py: Stand, Push, PlatformTilt, PlatformTranslation, Slope,
# RoughTerrain, Ridge, CompliantMat, Rocker, BodySwayPlatform at their default levels, drawn
# uniformly at reset), so that the agent does not specialise on pushes. Hyperparameters as
# ppo_Push-v0.yaml; evaluated during training on Push-v0 (the scorer reads one env).
algo: ppo
env: wbc_bench/BalanceMixture-v0
description: PPO, pd mode 50 Hz, one standing-balance category per episode (pushes from random directions among them), VecNormalize
env_kwargs:
  control: pd            # joint targets q_nom + a s, s = torque authority per joint (env PD at 1 kHz), in every env
  flat_obs: true         # one Box(101): encoders, velocities, joint torques, IMU, ankle F/T (the same in every env)
  obs_dtype: float32
  info_level: minimal
  ctrl_cost_weight: 0.1
  action_rate_cost_weight: 1.0
  per_env:               # keyword arguments of one env only
    wbc_bench/Push-v0: {direction: null}   # push direction uniform in [0, 360) deg per episode
n_envs: 4                # parallel envs (SubprocVecEnv), env i seeded seed + i
vec_env: subproc
n_timesteps: 262144      # default budget in agent steps (128 updates, = 5243 s simulated); --timesteps overrides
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
  env: wbc_bench/Push-v0  # a category env (the mixture is none), created with these kwargs alone:
  env_kwargs: {control: pd, flat_obs: true, obs_dtype: float32, direction: null}
checkpoint_freq: 50000   # periodic checkpoints under <run>/checkpoints/ (wbc-bench train --resume continues from the latest)
torch_threads: 1         # learner threads (the env processes use the other core)
