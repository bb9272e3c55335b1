# One held-out mismatch episode through a singular configuration, undamped against damped
# feedback (python -m experiments.segment_costs --config
# experiments/configs/segment_costs_singular.yaml --out results/segment_costs_singular).
#
# The draw of held-out task 54 (reset seed 55000, closed_loop_relief.yaml's) on which every
# policy's executed cost is ten times the usual: the encoding's bound plan (the agents'
# teacher, closed_loop_damped.yaml's "encoding bound") replayed open loop with
# closed_loop_relief.yaml's executor, without and with feedback_damping lambda = 0.005 m (the
# train split's pick, results/feedback_damping_mismatch).
env: WholeArmGraspDexterousMismatch-v0
task_seed: 54
env_seed: 55000
execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}
feedbacks: [open]
window: 0.05
policies:
  - {name: encoding bound undamped, kind: exhaustive, params: {fractions: [1.0, 0.75, 0.5, 0.25, 0.0], null_levels: [-1.0, 0.0, 1.0], max_evaluations: 3000}}
  - {name: encoding bound damped, kind: exhaustive, params: {fractions: [1.0, 0.75, 0.5, 0.25, 0.0], null_levels: [-1.0, 0.0, 1.0], max_evaluations: 3000}, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}

# --quick: a tiny run for the tests
quick:
  policies:
    - {name: encoding bound undamped, kind: exhaustive, params: {fractions: [1.0, 0.5, 0.0], null_levels: [0.0], max_evaluations: 30}}
    - {name: encoding bound damped, kind: exhaustive, params: {fractions: [1.0, 0.5, 0.0], null_levels: [0.0], max_evaluations: 30}, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}
