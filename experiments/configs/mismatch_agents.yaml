# Agents on the dexterous tier under model-plant mismatch, closed loop (python -m
# experiments.benchmark --config experiments/configs/mismatch_agents.yaml --out
# results/mismatch_agents): the default task and the tier's 28 held-out tasks, 3 plant draws
# each (the draws of experiments/configs/closed_loop.yaml: task N's are 1000 (N + 1) + 0, 1, 2),
# every policy on the measured state (the Mismatch ids' feedback="closed"); the `-fallback` rows
# with feedback="fallback" (a segment the model refuses from the measured state is planned from
# the model's planned state: open loop for that segment).
#
# agent-mismatch: the shipped tier agent (agents/pretrained/WholeArmGraspDexterousDiscrete-v0,
# trained in the model) trained on for 6000 steps in PyBullet under mismatch:
#   python -m agents.train --algo maskable_ppo --env-id WholeArmGraspDexterousMismatchDiscrete-v0 \
#       --timesteps 6000 --n-envs 1 --seed 0 \
#       --resume agents/pretrained/WholeArmGraspDexterousDiscrete-v0/model.zip \
#       --out runs/mismatch_finetune
#   python -m agents.ship runs/mismatch_finetune
# The receding-horizon planner on the same draws is in results/closed_loop.

env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
env_kwargs: {}
task_seeds: held_out
env_seeds: [0, 1, 2]
env_seed_stride: 1000
policies:
  - {name: fixed, kind: fixed, params: {n_segments: 1}}
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: agent-model, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0}}
  - {name: agent-mismatch, kind: agent, params: {pretrained: WholeArmGraspDexterousMismatchDiscrete-v0}}
  - {name: fixed-4-fallback, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: fallback}}
  - {name: agent-model-fallback, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0}, env_kwargs: {feedback: fallback}}
  - {name: agent-mismatch-fallback, kind: agent, params: {pretrained: WholeArmGraspDexterousMismatchDiscrete-v0}, env_kwargs: {feedback: fallback}}
reference: fixed-4
figures:
  planner: {it_max: 2, seed: 3}
