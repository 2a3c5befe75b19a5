# Residual PPO on top of MCB on wbc_bench/Push-v0: MCB (thesis 6.1, estimated base state)
# runs at 1 kHz in torque mode; the agent adds torques bounded by 10 % of tau_max, held
# for 20 ticks (a 50 Hz agent). MCB runs every tick, so an agent step costs ~20 MCB ticks.
algo: ppo
env: wbc_bench/Push-v0
description: MCB + PPO residual torques (+-10 % tau_max, 50 Hz), pushes of 25 N s from random directions
residual:
  scale: 0.1             # residual torque bound: +-0.1 tau_max per joint
  agent_every: 20        # physics ticks per agent action (50 Hz)
env_kwargs:
  control: torque        # required: MCB commands torques
  flat_obs: true
  info_level: minimal
  direction: null        # push direction uniform in [0, 360) deg per episode (env RNG)
  episode_seconds: 3.0   # push at t = 1 s, 2 s to recover: more episodes per CPU minute
n_envs: 2                # SubprocVecEnv: MCB is the bottleneck
vec_env: subproc
n_timesteps: 40960       # default budget in agent steps (80 updates, = 819 s simulated)
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
policy_kwargs:
  net_arch: {pi: [128, 128], vf: [128, 128]}
  activation_fn: tanh
  log_std_init: -1.5     # initial residual std 0.22 x 10 % tau_max: starts close to plain MCB
  ortho_init: true       # (the action head is initialized with gain 0.01: mean residual ~ 0)
hyperparams:
  learning_rate: 1.0e-4
  n_steps: 256           # per env: 2 x 256 = 512 steps (10 s simulated) per update
  batch_size: 128
  n_epochs: 10
  gamma: 0.98            # horizon ~50 agent steps = 1 s (a push recovery)
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
eval:
  freq: 10240            # every 20 updates and at the end (one MCB + residual episode: ~10 s here)
  n_episodes: 2
  seed: 1000
  env_kwargs: {info_level: full}
checkpoint_freq: 0
torch_threads: 1
