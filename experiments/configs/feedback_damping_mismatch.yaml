# Damped least squares in the feedback's joint motions under model-plant mismatch, on the
# dexterous tier's train split (python -m experiments.benchmark --config
# experiments/configs/feedback_damping_mismatch.yaml --out results/feedback_damping_mismatch
# --ray --workers 2).
#
# relief_release_mismatch.yaml's draws, policies and executor (its rows are lambda = 0), with
# ExecutionSettings.feedback_damping lambda [m] (wag_gym/sim/executor.py): the object and
# contact feedback's joint motions solve the mode's contact rows by damped least squares, so
# that a mode near a singular configuration asks for bounded references. The rows' singular
# values are 0.05-0.1 m/rad away from a singularity; lambda = 0.005-0.02 m damps them by
# 0.3-14 % there and bounds the gain at 1/(2 lambda) = 25-100 rad/m near one.
env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 lambda=0.005, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}}
  - {name: planner-2 lambda=0.005, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 lambda=0.005, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}}
  - {name: fixed-4 lambda=0.01, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.01}}}
  - {name: planner-2 lambda=0.01, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.01}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 lambda=0.01, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.01}}}
  - {name: fixed-4 lambda=0.02, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.02}}}
  - {name: planner-2 lambda=0.02, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.02}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 lambda=0.02, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.02}}}

reference: fixed-4 lambda=0.01

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
