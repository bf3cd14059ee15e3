# Residual PPO (agents.residual): PPO learns a correction to the rule's action, starting from zero correction.
# The RL Zoo's layout as ppo.yml (one top-level key per env ID); `defaults` is merged under every entry.
# `residual`: the rule, the action units per unit of correction, whether the learner sees the rule's action.
# The rules walk on a knife's edge of friction in double support (white noise of 0.01 on the rule's normalised
# torques makes CompassGaitStart's standing start slip within 5 steps), so exploration starts small: log_std_init
# -2.5 with scale 0.5 is a correction noise of 0.04.
defaults: &defaults
  policy: MlpPolicy
  n_envs: 8
  n_timesteps: 1.0e+6
  normalize: true
  residual: {rule: thesis, scale: 0.5, observe_rule_action: true}
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1.0e-4     # a lower rate than PPO's: the start is already good
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -2.5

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
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.5}
biped_envs/KneeWalkerWalk-v1: *KneeWalkerWalk
biped_envs/KneeWalkerStart-v0: &KneeWalkerStart
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.5}
biped_envs/KneeWalkerStart-v1: *KneeWalkerStart
biped_envs/KneeWalkerRecover-v0: &KneeWalkerRecover
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.5}
biped_envs/KneeWalkerRecover-v1: *KneeWalkerRecover
biped_envs/TorsoWalkerWalk-v0: &TorsoWalkerWalk
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.5}
biped_envs/TorsoWalkerWalk-v1: *TorsoWalkerWalk
biped_envs/TorsoWalkerStart-v0: &TorsoWalkerStart
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.5}
biped_envs/TorsoWalkerStart-v1: *TorsoWalkerStart
biped_envs/TorsoWalkerRecover-v0: &TorsoWalkerRecover
  <<: *defaults
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.5}
biped_envs/TorsoWalkerRecover-v1: *TorsoWalkerRecover
