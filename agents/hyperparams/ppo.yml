# PPO hyperparameters per environment, in the RL Zoo's layout (one top-level key per env ID).
# `defaults` is merged under every entry; an entry overrides what it names.
defaults: &defaults
  policy: MlpPolicy
  n_envs: 8
  n_timesteps: 1.0e+6
  normalize: true          # VecNormalize on observations and rewards; statistics saved beside the model
  n_steps: 256             # per env: 2048 transitions per update with 8 envs
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0

# Analytic compass gait with feet: cheap steps, so more parallel envs.
biped_envs/CompassGaitPassive-v0:
  <<: *defaults
  n_timesteps: 2.0e+5
biped_envs/CompassGaitWalk-v0:
  <<: *defaults
biped_envs/CompassGaitStart-v0:
  <<: *defaults
biped_envs/CompassGaitRecover-v0:
  <<: *defaults

# MuJoCo walkers.
biped_envs/CompassWalkerPassive-v0:
  <<: *defaults
  n_timesteps: 2.0e+5
biped_envs/CompassWalkerWalk-v0:
  <<: *defaults
biped_envs/CompassWalkerRecover-v0:
  <<: *defaults
biped_envs/FootedWalkerWalk-v0:
  <<: *defaults
biped_envs/FootedWalkerStart-v0:
  <<: *defaults
biped_envs/FootedWalkerRecover-v0:
  <<: *defaults
biped_envs/KneeWalkerWalk-v0:
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
biped_envs/KneeWalkerStart-v0:
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
biped_envs/KneeWalkerRecover-v0:
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
biped_envs/TorsoWalkerWalk-v0:
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
biped_envs/TorsoWalkerStart-v0:
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
biped_envs/TorsoWalkerRecover-v0:
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
