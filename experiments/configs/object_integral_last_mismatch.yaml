# The integral action of the object-pose feedback in the last segment only, chosen on the
# dexterous tier's train split under model-plant mismatch (python -m experiments.benchmark
# --config experiments/configs/object_integral_last_mismatch.yaml --out
# results/object_integral_last_mismatch --ray --workers 2).
#
# With the integral in every segment (experiments/configs/object_integral_gain_mismatch.yaml,
# g_I = 20) the held-out agents of issue 10 lose no episode to a goal miss but about twice as many
# to lost contacts, some in segments long before the goal (results/closed_loop_integral). Here
# the integral acts only in the segment that ends at t_goal
# (ExecutionSettings.object_integral_last_only, wag_gym/sim/executor.py), at g = 4 and g_I = 10,
# 20 and 40, for the same three policies on the same train episodes (task N's own draws,
# env_seed_stride 1000). Its g_I = 0 rows are object_integral_gain_mismatch's (the code path is
# the same bit for bit). The rule: over both studies, the setting with the most successes over
# the three policies' train episodes; ties go to the smaller g_I, then to the integral in every
# segment (the committed choice).

env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 gI=10 last, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 10.0, object_integral_last_only: true}}}
  - {name: planner-2 gI=10 last, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 10.0, object_integral_last_only: true}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=10 last, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 10.0, object_integral_last_only: true}}}
  - {name: fixed-4 gI=20 last, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, object_integral_last_only: true}}}
  - {name: planner-2 gI=20 last, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, object_integral_last_only: true}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=20 last, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, object_integral_last_only: true}}}
  - {name: fixed-4 gI=40 last, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 40.0, object_integral_last_only: true}}}
  - {name: planner-2 gI=40 last, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 40.0, object_integral_last_only: true}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=40 last, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 40.0, object_integral_last_only: true}}}

reference: fixed-4 gI=10 last

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
