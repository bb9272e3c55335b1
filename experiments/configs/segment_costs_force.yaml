# Executed against planned cost per segment, open loop against closed loop, with the contact
# feedback's squeeze relief (python -m experiments.segment_costs --config
# experiments/configs/segment_costs_force.yaml --out results/segment_costs_force): segment_costs.yaml
# with force_gain g_f = 3e-3 [m/(N s)] added to its executor (wag_gym/sim/executor.py). window: the
# span after each switch counted as its transient [s].
env: WholeArmGrasp-v0
execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003}
feedbacks: [open, closed]
window: 0.05
policies:
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}}
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}

# --quick: a tiny run for the tests
quick:
  policies:
    - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
