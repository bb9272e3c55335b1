# The training profile (python -m experiments.benchmark --full, experiments/training_profile.py).
#
# 1. Learning curves: every algorithm on the fixed-task (paper's) variant of its action space,
#    one run per seed (python -m agents.train with agents/configs/{algo}.yaml).
# 2. The randomized family: the algorithm that did best on the fixed-task variant with the same
#    action space (highest final success, then lowest final cost, mean over the seeds), trained
#    on the family's 64-task pool (the configs' `task_pool`) and evaluated on held-out tasks.
# 3. The best seed of the best algorithm of each variant is copied to agents/pretrained/{env id}/
#    (the agents the benchmark ships), then the benchmark table is evaluated as usual.

seeds: [0, 1, 2]
n_envs: 2

fixed:
  - {algo: ppo, env_id: WholeArmGraspBox-v0, timesteps: 12000}
  - {algo: a2c, env_id: WholeArmGraspBox-v0, timesteps: 12000}
  - {algo: sac, env_id: WholeArmGraspBox-v0, timesteps: 12000}
  - {algo: dqn, env_id: WholeArmGraspDiscrete-v0, timesteps: 12000}
  - {algo: maskable_ppo, env_id: WholeArmGraspDiscrete-v0, timesteps: 12000}

randomized:
  - {env_id: WholeArmGraspRandomBox-v0, like: WholeArmGraspBox-v0, timesteps: 30000}
  - {env_id: WholeArmGraspRandomDiscrete-v0, like: WholeArmGraspDiscrete-v0, timesteps: 30000}

# optional: one budget for every run (null: each entry's own), --set overrides for every run and
# per algorithm
timesteps: null
set: []
set_algo: {}

# --full --quick: a tiny run of the whole pipeline for the tests (deep-merged over the above)
quick:
  seeds: [0]
  timesteps: 64
  set: [vec_env=dummy, progress_bar=false, eval.freq=32, eval.n_episodes=2, checkpoint.freq=0]
  set_algo:
    ppo: [n_steps=16, batch_size=16, n_epochs=1]
    a2c: [n_steps=8]
    sac: [learning_starts=16, batch_size=16, buffer_size=256]
    dqn: [learning_starts=16, batch_size=16, buffer_size=256, target_update_interval=16]
    maskable_ppo: [n_steps=16, batch_size=16, n_epochs=1]
