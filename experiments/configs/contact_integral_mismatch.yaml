# The contact feedback without the integral action under model-plant mismatch, on the dexterous
# tier's train split (python -m experiments.benchmark --config
# experiments/configs/contact_integral_mismatch.yaml --out results/contact_integral_mismatch
# --ray --workers 2).
#
# g_I = 20 was chosen before the contact feedback existed (object_integral_gain_mismatch.yaml:
# 164 of 270 train episodes against 158 at g_I = 0), and g_c = 50 on top of it
# (contact_gain_mismatch.yaml: 184). The integral was there to remove goal misses, and on the
# held-out episodes it cost lost contacts (results/closed_loop_integral), which the contact
# feedback now closes. Here the other corner of that choice: g = 4, g_c = 50, g_I = 0, for the
# same three policies and draws. Its g_I = 20 comparison is contact_gain_mismatch.yaml's g_c = 50
# rows. The rule, as for every gain: the smallest g_I with the most successes over the three
# policies' train episodes.
env: WholeArmGraspDexterousMismatch-v0
physics: pybullet
# every plan made at reset and replayed open loop, as the closed-loop config's agents
env_kwargs: {feedback: open}

task_seeds: train
env_seeds: [0, 1, 2]
env_seed_stride: 1000

policies:
  - {name: fixed-4 gI=0 gc=50, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, contact_gain: 50.0}}}
  - {name: planner-2 gI=0 gc=50, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0, contact_gain: 50.0}}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10 gI=0 gc=50, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {execution_settings: {object_gain: 4.0, contact_gain: 50.0}}}

reference: fixed-4 gI=0 gc=50

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  env_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
