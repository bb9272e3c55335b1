# The agents of the dexterous tier's training profile beside the zero-decision plans, in
# PyBullet on the tier's held-out split (python -m experiments.benchmark --full --profile-config
# experiments/configs/training_dexterous.yaml --config experiments/configs/dexterous_agents.yaml
# --pretrained-dir runs/dexterous_profile/pretrained ...: the best seed of each algorithm by its
# final evaluation on the train split). The planner and the exhaustive search on the same tasks
# are results/dexterous (experiments/configs/dexterous.yaml).

env: WholeArmGraspDexterous-v0
physics: pybullet
env_kwargs: {}

task_seeds: held_out

policies:
  - {name: fixed, kind: fixed, params: {n_segments: 1}}
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: agent-maskable-ppo, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0}}
  - {name: agent-hybrid-ppo, kind: agent, params: {pretrained: WholeArmGraspDexterousParam-v0}}

reference: fixed-4

figures: {}

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0, 1]
  max_seeds: 1
