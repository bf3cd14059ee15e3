# The fair rules-vs-learning comparison of issue 14: every walker and task at -v1 (rewards that pay walking, not
# standing), the rules against plain PPO, residual PPO (the rule plus a learned
# correction) and PPO warm-started by cloning the rule, with 5 training seeds each.
# Budgets are caps: a learner stops once its evaluation success has levelled off (agents/plateau.py: no gain of
# more than 0.05 in the 3-evaluation mean over 10 evaluations, after at least 5e5 steps; or perfect success).
# Sized for a cluster: about 220 learner trials of 0.5-2 M steps (`--backend ray --address ...`, README); resumable,
# and `--envs GLOB` runs one walker's trials at a time on a small machine.
out: runs/sweeps/fair
seeds: [0, 1, 2, 3, 4]
episodes: 50
first_seed: 10000
train: {eval_freq: 20000, eval_episodes: 10, checkpoint_freq: 100000, plateau: {min_timesteps: 5.0e+5, patience: 10}}
groups:
  - {envs: [biped_envs/CompassGaitPassive-v1], controllers: [rule:passive, rule:thesis, ppo], budgets: [5.0e+5]}
  - {envs: [biped_envs/CompassWalkerPassive-v1], controllers: [rule:passive, rule:thesis, ppo], budgets: [5.0e+5]}
  - envs: [biped_envs/CompassGaitWalk-v1, biped_envs/CompassGaitRecover-v1, biped_envs/CompassWalkerWalk-v1,
           biped_envs/CompassWalkerRecover-v1]
    controllers: [rule:thesis, rule:virtual_gravity, ppo, residual_ppo, bc_ppo]
    budgets: [2.0e+6]
  # Starting from rest is the hard exploration problem (issue 14: PPO needs millions of steps to find the push-off):
  # the Start learners run to their budget unless their success is perfect.
  - envs: [biped_envs/CompassGaitStart-v1]
    controllers: [rule:thesis, rule:ankle_push_off, ppo, residual_ppo, bc_ppo]
    budgets: [2.0e+6]
    train: {plateau: {min_timesteps: 2.0e+6}}
  - envs: [biped_envs/FootedWalkerWalk-v1, biped_envs/FootedWalkerRecover-v1, biped_envs/KneeWalkerWalk-v1,
           biped_envs/KneeWalkerRecover-v1, biped_envs/TorsoWalkerWalk-v1, biped_envs/TorsoWalkerRecover-v1]
    controllers: [rule:thesis, rule:virtual_gravity, ppo, residual_ppo, bc_ppo]
    budgets: [2.0e+6]
  - envs: [biped_envs/FootedWalkerStart-v1, biped_envs/KneeWalkerStart-v1, biped_envs/TorsoWalkerStart-v1]
    controllers: [rule:thesis, rule:ankle_push_off, ppo, residual_ppo, bc_ppo]
    budgets: [2.0e+6]
    train: {plateau: {min_timesteps: 2.0e+6}}
report:
  out: docs/results_v1
  keep: trained_agents
  episodes: 50
  push_forces: [0, 20, 40, 60, 80, 100]
