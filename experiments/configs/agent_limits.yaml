# What limits the agents on the dexterous tier (python -m experiments.agent_limits).
#
# env_id: the agent's encoded id (its time bins and null levels bound the search);
# max_evaluations: the bound's search budget per task (baselines.search.decision_search with the
# encoding's switching fractions); tasks_per_split: null for every task of the tier's splits;
# bc_*: behaviour cloning of a fresh MaskablePPO (agents/configs/maskable_ppo.yaml's network) on
# the bound's train-split plans, one model per seed; bc_task_counts: the same clones taught only
# the first n train tasks' plans, for each n (held-out success against the number of tasks);
# rehearsed_bound: also the bound of plans that PyBullet executes (baselines.search.Rehearsal),
# on the held-out split.
env_id: WholeArmGraspDexterousDiscrete-v0
max_evaluations: 3000
tasks_per_split: null
bc_seeds: [0, 1, 2]
bc_epochs: 1500
bc_learning_rate: 1.0e-3
bc_task_counts: [10, 20]
rehearsed_bound: true

# --quick: a tiny run for the tests
quick: {max_evaluations: 60, tasks_per_split: 2, bc_seeds: [0], bc_epochs: 20, bc_task_counts: [1]}
