# The object-pose feedback's gain under model-plant mismatch, chosen on the dexterous tier's
# train split (python -m experiments.benchmark --config
# experiments/configs/object_feedback_gain_mismatch.yaml --out
# results/object_feedback_gain_mismatch).
#
# experiments/configs/object_feedback_gain.yaml picks g = 4 on the train split without
# mismatch, and experiments/configs/closed_loop_feedback.yaml runs the held-out mismatch
# episodes at that gain. There, the agents that meet issue 10's cost and time parts miss four
# episodes by goal errors of 1.01-1.18 degrees against the 1-degree tolerance. This asks whether
# the plant draws want a stiffer feedback: the same three draws per task as the closed-loop
# config (task N's own, env_seed_stride 1000), on the train split only, at g = 4, 6 and 8, for a
# zero-decision plan, the planner at it_max 2 and the model ensemble's branch and bound
# improving 10 (runs/clone_agent, experiments/configs/clone_agent.yaml). The rule, as the
# nominal study's: the smallest gain with the most successes over the three policies' train
# episodes.

env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 g=4, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
  - {name: fixed-4 g=6, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 6.0}}}
  - {name: fixed-4 g=8, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 8.0}}}
  - {name: planner-2 g=4, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0}}}
  - {name: planner-2 g=6, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 6.0}}}
  - {name: planner-2 g=8, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 8.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 g=4, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 g=6, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 6.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 g=8, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 8.0}}}

reference: fixed-4 g=4

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
