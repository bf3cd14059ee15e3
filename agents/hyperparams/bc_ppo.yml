# PPO warm-started from the rule (agents.warm_start): behaviour cloning on the rule's episodes, then PPO.
# The RL Zoo's layout as ppo.yml (one top-level key per env ID); `defaults` is merged under every entry.
# `warm_start`: the rule, the demonstration episodes, the cloning epochs, and DAgger rounds (0: plain cloning).
# The actor is wider than PPO's: a clone of the thesis rule must be within about 0.01 of its normalised torques in
# double support (CompassGaitStart, 10 check episodes: [64, 64] 100 epochs 0.2, [256, 256] 0.6).
defaults: &defaults
  policy: MlpPolicy
  n_envs: 8
  n_timesteps: 1.0e+6
  normalize: true
  warm_start: {rule: thesis, episodes: 20, epochs: 50, dagger_rounds: 2}
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1.0e-4     # a lower rate than PPO's: fine-tuning the clone
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [256, 256], vf: [64, 64]}
    log_std_init: -2.5      # the clone's exploration noise (cloning fits only the mean)

# Analytic compass gait with feet: cheap steps, so more parallel envs.
biped_envs/CompassGaitPassive-v0: &CompassGaitPassive
  <<: *defaults
  n_timesteps: 2.0e+5
biped_envs/CompassGaitPassive-v1: *CompassGaitPassive
biped_envs/CompassGaitWalk-v0: &CompassGaitWalk
  <<: *defaults
biped_envs/CompassGaitWalk-v1: *CompassGaitWalk
biped_envs/CompassGaitStart-v0: &CompassGaitStart
  <<: *defaults
biped_envs/CompassGaitStart-v1: *CompassGaitStart
biped_envs/CompassGaitRecover-v0: &CompassGaitRecover
  <<: *defaults
biped_envs/CompassGaitRecover-v1: *CompassGaitRecover

# MuJoCo walkers.
biped_envs/CompassWalkerPassive-v0: &CompassWalkerPassive
  <<: *defaults
  n_timesteps: 2.0e+5
biped_envs/CompassWalkerPassive-v1: *CompassWalkerPassive
biped_envs/CompassWalkerWalk-v0: &CompassWalkerWalk
  <<: *defaults
biped_envs/CompassWalkerWalk-v1: *CompassWalkerWalk
biped_envs/CompassWalkerRecover-v0: &CompassWalkerRecover
  <<: *defaults
biped_envs/CompassWalkerRecover-v1: *CompassWalkerRecover
biped_envs/FootedWalkerWalk-v0: &FootedWalkerWalk
  <<: *defaults
biped_envs/FootedWalkerWalk-v1: *FootedWalkerWalk
biped_envs/FootedWalkerStart-v0: &FootedWalkerStart
  <<: *defaults
biped_envs/FootedWalkerStart-v1: *FootedWalkerStart
biped_envs/FootedWalkerRecover-v0: &FootedWalkerRecover
  <<: *defaults
biped_envs/FootedWalkerRecover-v1: *FootedWalkerRecover
biped_envs/KneeWalkerWalk-v0: &KneeWalkerWalk
  <<: *defaults
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [128, 128]}, log_std_init: -2.5}
biped_envs/KneeWalkerWalk-v1: *KneeWalkerWalk
biped_envs/KneeWalkerStart-v0: &KneeWalkerStart
  <<: *defaults
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [128, 128]}, log_std_init: -2.5}
biped_envs/KneeWalkerStart-v1: *KneeWalkerStart
biped_envs/KneeWalkerRecover-v0: &KneeWalkerRecover
  <<: *defaults
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [128, 128]}, log_std_init: -2.5}
biped_envs/KneeWalkerRecover-v1: *KneeWalkerRecover
biped_envs/TorsoWalkerWalk-v0: &TorsoWalkerWalk
  <<: *defaults
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [128, 128]}, log_std_init: -2.5}
biped_envs/TorsoWalkerWalk-v1: *TorsoWalkerWalk
biped_envs/TorsoWalkerStart-v0: &TorsoWalkerStart
  <<: *defaults
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [128, 128]}, log_std_init: -2.5}
biped_envs/TorsoWalkerStart-v1: *TorsoWalkerStart
biped_envs/TorsoWalkerRecover-v0: &TorsoWalkerRecover
  <<: *defaults
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [128, 128]}, log_std_init: -2.5}
biped_envs/TorsoWalkerRecover-v1: *TorsoWalkerRecover
