# The benchmark on the dexterous tier with object-pose feedback in PyBullet (python -m
# experiments.benchmark --config experiments/configs/dexterous_feedback.yaml --out
# results/dexterous_feedback).
#
# experiments/configs/dexterous.yaml (results/dexterous: the joint tracking alone) with
# execution_settings {object_gain: 4.0}: within each segment PyBullet's joint references follow
# the measured object through the contact rows of the plan's mode (wag_gym/sim/executor.py). The
# gain is the one experiments/configs/object_feedback_gain.yaml picks on the tier's train split
# (results/object_feedback_gain); this config runs the held-out split. The decisions are the
# same as without the feedback: every policy plans on the model, and only the execution differs.
#
# Agents: the shipped agent alone and with a lookahead (baselines.policies.GuidedPolicy), and the
# clones of plans PyBullet executes, made by python -m experiments.clone_agent --config
# experiments/configs/clone_agent_rehearsed.yaml --runs runs/clone_agent_rehearsed (deterministic
# under their seeds; runs/ is not committed), alone and with a lookahead of 20 and 200 model
# segments. exhaustive-rehearsed (96 % in results/dexterous, 65 s per task) is left out: its
# rehearsals would also execute with the feedback, and the exhaustive plan is the cost reference.

env: WholeArmGraspDexterous-v0
physics: pybullet
env_kwargs: {execution_settings: {object_gain: 4.0}}

task_seeds: held_out

policies:
  - {name: random, kind: random, seeds: [0, 1, 2, 3, 4]}
  - {name: fixed, kind: fixed, params: {n_segments: 1}}
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: greedy, kind: greedy, params: {grid: 0.25, horizons: [1, 2, 4]}}
  - {name: planner-2, kind: planner, params: {it_max: 2}, seeds: [0, 1, 2]}
  - {name: planner-10, kind: planner, params: {it_max: 10}, seeds: [0, 1, 2]}
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25, max_evaluations: 8000}}
  - {name: agent-dexterous-discrete, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0}}
  - {name: agent + lookahead 20, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 20}}
  - {name: agent + lookahead 200, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 200}}
  - {name: clone 0, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0}}
  - {name: clone 1, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1}}
  - {name: clone 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2}}
  - {name: clone 0 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 20}}
  - {name: clone 1 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 20}}
  - {name: clone 2 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 20}}
  - {name: clone 0 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200}}
  - {name: clone 1 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200}}
  - {name: clone 2 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200}}
  # the lookahead as a beam over the agent's most probable actions (GuidedPolicy top_k), the
  # top_k per budget that experiments/configs/lookahead_beam.yaml picks on the train split
  - {name: clone 0 + lookahead 20 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 20, top_k: 2}}
  - {name: clone 1 + lookahead 20 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 20, top_k: 2}}
  - {name: clone 2 + lookahead 20 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 20, top_k: 2}}
  - {name: clone 0 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200, top_k: 5}}
  - {name: clone 1 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200, top_k: 5}}
  - {name: clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200, top_k: 5}}
  # the clones of the model's cheapest plans (runs/clone_agent, made by python -m
  # experiments.clone_agent --config experiments/configs/clone_agent.yaml --runs runs/clone_agent):
  # with the feedback PyBullet executes what the model plans, so the rehearsal need not filter them
  - {name: model clone 0 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 200, top_k: 5}}
  - {name: model clone 1 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 200, top_k: 5}}
  - {name: model clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 200, top_k: 5}}
  - {name: model clone 0 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 60, top_k: 3, first_found: false}}
  - {name: model clone 1 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 60, top_k: 3, first_found: false}}
  - {name: model clone 2 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 60, top_k: 3, first_found: false}}
  # the clones of the model's cheapest plans from the tier-like starts of the wide draws
  # (runs/clone_agent_grasps, experiments/configs/clone_agent_grasps.yaml): alone, with the
  # lookahead, and with a branch and bound over the beam (first_found: false, the cheapest plan
  # within the budget)
  - {name: grasp clone 0, kind: agent, params: {run: runs/clone_agent_grasps/seed_0}}
  - {name: grasp clone 1, kind: agent, params: {run: runs/clone_agent_grasps/seed_1}}
  - {name: grasp clone 2, kind: agent, params: {run: runs/clone_agent_grasps/seed_2}}
  - {name: grasp clone 0 + lookahead 20, kind: agent, params: {run: runs/clone_agent_grasps/seed_0, lookahead: 20}}
  - {name: grasp clone 1 + lookahead 20, kind: agent, params: {run: runs/clone_agent_grasps/seed_1, lookahead: 20}}
  - {name: grasp clone 2 + lookahead 20, kind: agent, params: {run: runs/clone_agent_grasps/seed_2, lookahead: 20}}
  - {name: grasp clone 0 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_grasps/seed_0, lookahead: 200, top_k: 5}}
  - {name: grasp clone 1 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_grasps/seed_1, lookahead: 200, top_k: 5}}
  - {name: grasp clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_grasps/seed_2, lookahead: 200, top_k: 5}}
  - {name: grasp clone 0 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent_grasps/seed_0, lookahead: 60, top_k: 3, first_found: false}}
  - {name: grasp clone 1 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent_grasps/seed_1, lookahead: 60, top_k: 3, first_found: false}}
  - {name: grasp clone 2 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent_grasps/seed_2, lookahead: 60, top_k: 3, first_found: false}}

  # the branch and bound stopped 10 segments after its first plan (GuidedPolicy improve): the
  # first-found beam's plan, made cheaper within a bounded time
  - {name: model clone 0 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 60, top_k: 3, first_found: false, improve: 10}}
  - {name: model clone 1 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 60, top_k: 3, first_found: false, improve: 10}}
  - {name: model clone 2 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 60, top_k: 3, first_found: false, improve: 10}}
  # the three model clones as one agent (wag_gym.evaluation.sb3.AgentEnsemble: their mean
  # probabilities), alone and with the same searches
  - {name: model ensemble, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2]}}
  - {name: model ensemble + lookahead 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}}
  - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}}
  - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}}

reference: exhaustive
# each policy's cost against the paper's planner at it_max 10 on the episodes both solve
versus: [planner-10]

figures:
  planner: {it_max: 2, seed: 3}

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0, 1]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
    exhaustive: {grid: 0.5, max_evaluations: 300}
    greedy: {grid: 0.5, horizons: [1]}
  figures:
    planner: {it_max: 1, seed: 3}
