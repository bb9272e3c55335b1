# The contact feedback's squeeze relief under model-plant mismatch, on the dexterous tier's train
# split (python -m experiments.benchmark --config experiments/configs/force_gain_mismatch.yaml
# --out results/force_gain_mismatch --ray --workers 2).
#
# Without mismatch the open loop's links press harder than the plan's normal forces as the object
# creeps from the plan, and the closed loop costs 2.6-3.2 % less than the open loop on the paper's
# task (results/closed_loop_contact, results/segment_costs), outside issue 10's 2 % band. The
# squeeze relief (ExecutionSettings.force_gain g_f [m/(N s)], wag_gym/sim/executor.py) opens each
# touching mode link by its integrated normal-force excess over the plan's; g_f = 3e-3 brings the
# two loops within the band (results/segment_costs_force). Here: what that costs under the drawn
# plants, with the same draws, policies and executor as contact_gain_mismatch.yaml's g_c = 50
# rows (g_f = 0 is that code path bit for bit), for g_f = 0, 1e-3 and 3e-3.
env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 gf=0.0, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.0}}}
  - {name: planner-2 gf=0.0, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gf=0.0, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.0}}}
  - {name: fixed-4 gf=0.001, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.001}}}
  - {name: planner-2 gf=0.001, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.001}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gf=0.001, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.001}}}
  - {name: fixed-4 gf=0.003, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003}}}
  - {name: planner-2 gf=0.003, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gf=0.003, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003}}}

reference: fixed-4 gf=0.0

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
