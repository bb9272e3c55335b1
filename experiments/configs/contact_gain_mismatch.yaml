# The executor's contact feedback under model-plant mismatch, its gain chosen on the dexterous
# tier's train split (python -m experiments.benchmark --config
# experiments/configs/contact_gain_mismatch.yaml --out results/contact_gain_mismatch --ray
# --workers 2).
#
# Lost contacts are most of the held-out agents' failures with the object-pose feedback and its
# integral action (results/closed_loop_integral), and a link thinner than the model's (the drawn
# link radius) is the quantity neither stiffer tracking nor the fallback absorbs
# (results/mismatch_limits). The contact feedback (ExecutionSettings.contact_gain g_c [1/s],
# wag_gym/sim/executor.py) integrates each mode link's measured separation from the object and
# closes it through the mode's normal rows. Here: the same draws (task N's own, env_seed_stride
# 1000), the train split only, the chosen feedback (g = 4, g_I = 20) with g_c = 10, 20, 50 and
# 100, for the same three policies (100 added after 50, the first grid's edge, had the most
# successes). Its g_c = 0 rows are object_integral_gain_mismatch's g_I = 20
# rows (the code path is the same bit for bit). The rule, as for g and g_I: the smallest g_c with
# the most successes over the three policies' train episodes.

env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 gc=10, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 10.0}}}
  - {name: planner-2 gc=10, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 10.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gc=10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 10.0}}}
  - {name: fixed-4 gc=20, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 20.0}}}
  - {name: planner-2 gc=20, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 20.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gc=20, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 20.0}}}
  - {name: fixed-4 gc=50, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
  - {name: planner-2 gc=50, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gc=50, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
  - {name: fixed-4 gc=100, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 100.0}}}
  - {name: planner-2 gc=100, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 100.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gc=100, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 100.0}}}

reference: fixed-4 gc=10

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
