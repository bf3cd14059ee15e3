env_id: biped_envs/CompassGaitStart-v1
algo: bc_ppo
seed: 0
env_kwargs: {}
n_envs: 8
timesteps: 2000000
vec: dummy
hyperparams:
  policy: MlpPolicy
  n_envs: 8
  n_timesteps: 1000000.0
  normalize: true
  warm_start:
    rule: thesis
    episodes: 20
    epochs: 50
    dagger_rounds: 2
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0001
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
      pi:
      - 256
      - 256
      vf:
      - 64
      - 64
    log_std_init: -2.5
plateau:
  min_timesteps: 2000000
  patience: 10
  window: 3
  tolerance: 0.05
versions:
  biped_envs: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  python: 3.11.7
