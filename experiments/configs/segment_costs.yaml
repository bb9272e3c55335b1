# Executed against planned cost per segment, open loop against closed loop
# (python -m experiments.segment_costs): the default task without mismatch, with the executor of
# experiments/configs/closed_loop_contact.yaml's nominal section (the object-pose feedback, its
# integral action and the contact feedback), and that section's three policies. window: the
# span after each switch counted as its transient [s].
env: WholeArmGrasp-v0
execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}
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
