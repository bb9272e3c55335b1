# The object-pose feedback's gain, chosen on the dexterous tier's train split (python -m
# experiments.benchmark --config experiments/configs/object_feedback_gain.yaml --out
# results/object_feedback_gain).
#
# ExecutionSettings.object_gain g (wag_gym/sim/executor.py): within each segment PyBullet's joint
# references follow the measured object, theta_plan += g dtheta(q_plan - q), through the contact
# rows of the plan's mode. The same plans at g = 0 (the joint tracking alone, every other result)
# and g = 1, 2, 3, 4, 6, 8, for a zero-decision plan, a planner and the shipped agent with a 200-segment
# lookahead (plans found in the model, often at the edge of feasibility). The held-out split is not
# used here: the gain this picks is what experiments/configs/dexterous_feedback.yaml runs there.
# The rule: the smallest gain with the most successes over the three policies' train episodes.

env: WholeArmGraspDexterous-v0
physics: pybullet
env_kwargs: {}

task_seeds: train

policies:
  - {name: fixed-4 g=0, kind: fixed, params: {n_segments: 4}}
  - {name: fixed-4 g=1, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 1.0}}}
  - {name: fixed-4 g=2, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 2.0}}}
  - {name: fixed-4 g=3, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 3.0}}}
  - {name: fixed-4 g=4, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
  - {name: fixed-4 g=6, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 6.0}}}
  - {name: fixed-4 g=8, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 8.0}}}
  - {name: planner-2 g=0, kind: planner, params: {it_max: 2}, seeds: [0]}
  - {name: planner-2 g=1, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 1.0}}}
  - {name: planner-2 g=2, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 2.0}}}
  - {name: planner-2 g=3, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 3.0}}}
  - {name: planner-2 g=4, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 4.0}}}
  - {name: planner-2 g=6, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 6.0}}}
  - {name: planner-2 g=8, kind: planner, params: {it_max: 2}, seeds: [0], env_kwargs: {execution_settings: {object_gain: 8.0}}}
  - {name: agent + lookahead 200 g=0, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}}
  - {name: agent + lookahead 200 g=1, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}, env_kwargs: {execution_settings: {object_gain: 1.0}}}
  - {name: agent + lookahead 200 g=2, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}, env_kwargs: {execution_settings: {object_gain: 2.0}}}
  - {name: agent + lookahead 200 g=3, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}, env_kwargs: {execution_settings: {object_gain: 3.0}}}
  - {name: agent + lookahead 200 g=4, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
  - {name: agent + lookahead 200 g=6, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}, env_kwargs: {execution_settings: {object_gain: 6.0}}}
  - {name: agent + lookahead 200 g=8, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}, env_kwargs: {execution_settings: {object_gain: 8.0}}}

reference: fixed-4 g=0


max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
