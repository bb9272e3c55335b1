# The squeeze relief with its release under model-plant mismatch, on the dexterous tier's train
# split (python -m experiments.benchmark --config experiments/configs/relief_release_mismatch.yaml
# --out results/relief_release_mismatch --ray --workers 2).
#
# force_gain_mismatch.yaml's draws, policies and executor at g_f = 3e-3, with the relief released
# for the rest of the episode once the object is 1 mm or 0.5 deg off the plan
# (ExecutionSettings.relief_position_limit, relief_angle_limit; wag_gym/sim/executor.py). On
# the paper's task without mismatch the object stays within those limits, so the relief keeps
# its agreement there (tests/test_object_feedback.py). Its comparisons: force_gain_mismatch.yaml's
# g_f = 0 rows (no relief) and g_f = 3e-3 rows (never released).
env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 released, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}}}
  - {name: planner-2 released, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 released, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}}}

reference: fixed-4 released

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
