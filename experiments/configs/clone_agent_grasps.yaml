# The dexterous tier's agent by imitation, taught from the starts the tier's tasks have
# (python -m experiments.clone_agent --config experiments/configs/clone_agent_grasps.yaml
#  --out results/dexterous_clone_grasps --runs runs/clone_agent_grasps).
#
# As clone_agent.yaml (the model's cheapest plans over the encoding's actions), but each wide
# draw is taught from four starts: its derived grasp (-1, all clone_agent.yaml teaches) and its
# first three admissible grasps (wag_gym.grasp.admissible_grasps, 0 to 2). 29 of the tier's 58
# tasks start from an admissible grasp (their entries' "grasp" >= 0), none of the wide draws
# clone_agent.yaml teaches does; there more draws did not help (results/dexterous_clone: 16-18
# of 28 held-out from 100 draws to 800). 200 draws, 800 starts. No rehearsal: with the
# object-pose feedback (experiments/configs/dexterous_feedback.yaml) PyBullet executes the
# model's plans, and the benchmark measures that. bc_epochs 4000, not the other configs' 2000:
# on these 1583 decisions 2000 full-batch epochs leave the clones short of their own train split
# (24-27 of 30, loss 0.13-0.16); the rule was the fewest of 2000, 4000 and 6000 epochs with
# which clone seed 0 fits its train split as the smaller sets' clones do (28 of 30), judged on
# the train split only. scaling: the clones of the first 100 draws' 400 starts.
env_id: WholeArmGraspDexterousDiscrete-v0
max_evaluations: 3000
wide_seeds: [1000, 1200]
wide_grasps: [-1, 0, 1, 2]
tier_tasks: null
eval_tasks: null
bc_seeds: [0, 1, 2]
bc_epochs: 4000
bc_learning_rate: 1.0e-3
net_arch: [128, 128]
scaling: [400]
ship_seed: 0
lookahead: [20, 200]
pybullet: false

# --quick: a tiny run for the tests
quick: {max_evaluations: 60, wide_seeds: [1000, 1002], tier_tasks: 1, eval_tasks: 1,
        bc_seeds: [0], bc_epochs: 20, scaling: [3], lookahead: [3]}
