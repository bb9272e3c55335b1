# The dexterous tier's agent by imitation (python -m experiments.clone_agent).
#
# env_id: the agent's encoded id (its time bins and null levels are the demonstrations'
# actions); max_evaluations: the bound's search budget per task (as agent_limits.yaml);
# wide_seeds: [start, stop) of the wide family's draws taught besides the tier's train split,
# outside 0..199 (the reachable-set study's draws, the tier's pool, held-out split included);
# tier_tasks / eval_tasks: null for every task of the tier's train split (taught) and of each
# split (evaluated), else the first n; bc_*: behaviour cloning of a fresh MaskablePPO with the
# network net_arch, one model per seed; scaling: also clones of the train split and the first n
# draws, for the held-out success against the draws taught; ship_seed: the clone --ship ships;
# lookahead: each agent also guides a model search of these budgets of segments
# (baselines.policies.GuidedPolicy); pybullet: every policy also on the held-out split in PyBullet.
env_id: WholeArmGraspDexterousDiscrete-v0
max_evaluations: 3000
wide_seeds: [1000, 1800]
tier_tasks: null
eval_tasks: null
bc_seeds: [0, 1, 2]
bc_epochs: 2000
bc_learning_rate: 1.0e-3
net_arch: [128, 128]
scaling: [0, 100, 200, 400]
ship_seed: 0
lookahead: [20, 200]
pybullet: true

# --quick: a tiny run for the tests
quick: {max_evaluations: 60, wide_seeds: [1000, 1002], tier_tasks: 1, eval_tasks: 1,
        bc_seeds: [0], bc_epochs: 20, scaling: [0, 1], lookahead: [3]}
