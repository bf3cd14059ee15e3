# The rules-vs-PPO experiment of docs/results/: PPO with 3 seeds against the rules on the analytic compass gait and
# the MuJoCo footed walker, Walk / Start / Recover. `python train.py sweep sweeps/results.yml` trains and evaluates
# every trial (resumable; runs/sweeps/results/), then builds the report (agents/experiment.py).
out: runs/sweeps/results
seeds: [0, 1, 2]
episodes: 50          # evaluation episodes of each trial (results.csv), on env seeds 10000 ... 10049
first_seed: 10000
groups:   # in the report's order; the Start tasks compare with the ankle push-off rule, the others with virtual gravity
  - {envs: [biped_envs/CompassGaitWalk-v0], controllers: [rule:thesis, rule:virtual_gravity, ppo], budgets: [5.0e+5]}
  - {envs: [biped_envs/CompassGaitStart-v0], controllers: [rule:thesis, rule:ankle_push_off, ppo], budgets: [5.0e+5]}
  - {envs: [biped_envs/CompassGaitRecover-v0], controllers: [rule:thesis, rule:virtual_gravity, ppo], budgets: [5.0e+5]}
  - {envs: [biped_envs/FootedWalkerWalk-v0], controllers: [rule:thesis, rule:virtual_gravity, ppo], budgets: [3.0e+5]}
  - {envs: [biped_envs/FootedWalkerStart-v0], controllers: [rule:thesis, rule:ankle_push_off, ppo], budgets: [3.0e+5]}
  - {envs: [biped_envs/FootedWalkerRecover-v0], controllers: [rule:thesis, rule:virtual_gravity, ppo],
     budgets: [3.0e+5]}
report:
  out: docs/results
  episodes: 50
  push_forces: [0, 20, 40, 60, 80, 100]   # success against push magnitude, on the Recover tasks
  keep: trained_agents                    # trained_agents/ppo/<env>_seed<k>/, committed
