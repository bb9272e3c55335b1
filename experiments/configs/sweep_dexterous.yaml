# The sweep benchmark on the dexterous tier (python -m experiments.speed.sweep --config
# experiments/configs/sweep_dexterous.yaml --out results/sweep_dexterous): the tier's exhaustive
# search (the `exhaustive` row of experiments/configs/dexterous.yaml: 0.25 s grid, at most 8000
# evaluations, about 20 s per task) on the default task and the first 20 held-out tier tasks,
# executed in PyBullet: units about six times longer than sweep.yaml's, so Ray's fixed start-up
# weighs less.

env: WholeArmGraspDexterous-v0
physics: pybullet
env_kwargs: {}
# the first 20 of the tier's held-out tasks (wag_gym.envs.task_family.dexterous_split("held_out"))
task_seeds: [1, 4, 5, 8, 10, 12, 14, 15, 18, 20, 21, 23, 26, 28, 29, 31, 34, 36, 38, 40]
policies:
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25, max_evaluations: 8000}}
reference: exhaustive
