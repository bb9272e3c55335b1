# The dexterous tier's agent by imitation of plans PyBullet executes
# (python -m experiments.clone_agent --config experiments/configs/clone_agent_rehearsed.yaml
#  --out results/dexterous_clone_rehearsed --runs runs/clone_agent_rehearsed).
#
# As clone_agent.yaml, but with rehearse: the encoding's bound keeps a plan only when it also
# reaches the goal rehearsed in a nominal PyBullet world of the task (baselines.search.Rehearsal),
# so the demonstrations are plans PyBullet executes, not the model's cheapest. 200 wide draws:
# clone_agent.yaml's clones gain nothing beyond 100 (results/dexterous_clone).
env_id: WholeArmGraspDexterousDiscrete-v0
max_evaluations: 3000
wide_seeds: [1000, 1200]
tier_tasks: null
eval_tasks: null
bc_seeds: [0, 1, 2]
bc_epochs: 2000
bc_learning_rate: 1.0e-3
net_arch: [128, 128]
scaling: [0, 100]
ship_seed: 0
rehearse: true
lookahead: [20, 200]
pybullet: true
# the agents' searches that keep only plans a nominal PyBullet world executes
# (GuidedPolicy(rehearse=True)), and the paper's planner at it_max 10 as the reference of cost and
# decision time (benchmark seeds of experiments/configs/dexterous.yaml), both on the held-out split
# in PyBullet
rehearsed_lookahead: [20, 200, 1000]
planner: {it_max: 10, seeds: [0, 1, 2]}

# --quick: a tiny run for the tests
quick: {max_evaluations: 60, wide_seeds: [1000, 1002], tier_tasks: 1, eval_tasks: 1,
        bc_seeds: [0], bc_epochs: 20, scaling: [1], lookahead: [3],
        rehearsed_lookahead: [3], planner: {it_max: 1, seeds: [0]}}
