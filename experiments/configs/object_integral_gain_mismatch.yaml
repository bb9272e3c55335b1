# The object-pose feedback's integral action under model-plant mismatch, chosen on the dexterous
# tier's train split (python -m experiments.benchmark --config
# experiments/configs/object_integral_gain_mismatch.yaml --out
# results/object_integral_gain_mismatch --ray --workers 2).
#
# experiments/configs/object_feedback_gain_mismatch.yaml keeps the proportional gain g = 4 under
# mismatch; with it the held-out agents of issue 10 miss four episodes by goal errors of
# 1.01-1.18 degrees against the 1-degree tolerance (results/closed_loop_feedback). This asks
# whether the integral of the pose error (ExecutionSettings.object_integral_gain g_I [1/s],
# wag_gym/sim/executor.py) closes them: the same draws (task N's own, env_seed_stride 1000), the
# train split only, g = 4 and g_I = 0 (today's feedback, the rows of
# results/object_feedback_gain_mismatch again), 2, 5, 10, 20 and 40, for the same three
# policies (40 added after 20, the first grid's edge, had the most successes).
# The rule, as for g: the smallest g_I with the most successes over the three policies' train
# episodes.

env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 gI=0, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 0.0}}}
  - {name: planner-2 gI=0, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 0.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=0, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 0.0}}}
  - {name: fixed-4 gI=2, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 2.0}}}
  - {name: planner-2 gI=2, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 2.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=2, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 2.0}}}
  - {name: fixed-4 gI=5, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 5.0}}}
  - {name: planner-2 gI=5, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 5.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 5.0}}}
  - {name: fixed-4 gI=10, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 10.0}}}
  - {name: planner-2 gI=10, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 10.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 10.0}}}
  - {name: fixed-4 gI=20, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
  - {name: planner-2 gI=20, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=20, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
  - {name: fixed-4 gI=40, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 40.0}}}
  - {name: planner-2 gI=40, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 40.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=40, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 40.0}}}

reference: fixed-4 gI=0

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
