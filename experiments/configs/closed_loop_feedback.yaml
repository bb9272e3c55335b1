# The closed loop under model-plant mismatch with object-pose feedback inside every segment
# (python -m experiments.closed_loop --config experiments/configs/closed_loop_feedback.yaml --out
# results/closed_loop_feedback, issue 10).
#
# experiments/configs/closed_loop.yaml (results/closed_loop) closes the loop at the decisions:
# each decision starts from PyBullet's measured state, while within a segment the joints track
# the plan and the object goes where the contacts take it. Here PyBullet's executor also closes
# it within the segments: execution_settings {object_gain: 4.0} (wag_gym/sim/executor.py; the
# gain experiments/configs/object_feedback_gain.yaml picks on the tier's train split) makes the
# joints' references follow the measured object through the plan's contact rows. The same
# tasks and mismatch draws as closed_loop.yaml (the default task and the tier's 28 held-out
# tasks, 3 draws each, task N's own), so each row compares with its row there.
#
# Agents: the shipped agent with a 20-segment lookahead and the clones of plans PyBullet executes
# (runs/clone_agent_rehearsed, made by python -m experiments.clone_agent --config
# experiments/configs/clone_agent_rehearsed.yaml) with 20 and 200 segments. They plan on the model at
# reset and replay open loop, as the planner's open-loop row does.

sections:
  mismatch:
    title: Under model-plant mismatch, with object-pose feedback (default task and the tier's held-out tasks)
    env: WholeArmGraspDexterousMismatch-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0}}
    task_seeds: held_out
    env_seeds: [0, 1, 2]
    env_seed_stride: 1000
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: agent + lookahead 20, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0, lookahead: 20}, env_kwargs: {feedback: open}}
      - {name: clone 0 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 20}, env_kwargs: {feedback: open}}
      - {name: clone 1 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 20}, env_kwargs: {feedback: open}}
      - {name: clone 2 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 20}, env_kwargs: {feedback: open}}
      - {name: clone 0 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200}, env_kwargs: {feedback: open}}
      - {name: clone 1 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200}, env_kwargs: {feedback: open}}
      - {name: clone 2 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200}, env_kwargs: {feedback: open}}
      # the beam over each clone's 5 most probable actions (experiments/configs/lookahead_beam.yaml)
      - {name: clone 0 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: clone 1 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      # the clones of the model's cheapest plans (runs/clone_agent, experiments/configs/clone_agent.yaml)
      - {name: model clone 0 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: model clone 1 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: model clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: model clone 0 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model clone 1 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model clone 2 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      # the clones from the tier-like starts (runs/clone_agent_grasps, experiments/configs/clone_agent_grasps.yaml)
      - {name: grasp clone 0 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_grasps/seed_0, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: grasp clone 1 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_grasps/seed_1, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: grasp clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_grasps/seed_2, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: grasp clone 0 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent_grasps/seed_0, lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: grasp clone 1 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent_grasps/seed_1, lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: grasp clone 2 + branch and bound 60 top 3, kind: agent, params: {run: runs/clone_agent_grasps/seed_2, lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      # receding horizon: the lookahead searched again from PyBullet's measured state at every decision
      - {name: clone 0 + lookahead 200 top 5 re-planned, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200, top_k: 5, replan: true}, env_kwargs: {feedback: fallback}}
      - {name: clone 1 + lookahead 200 top 5 re-planned, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200, top_k: 5, replan: true}, env_kwargs: {feedback: fallback}}
      - {name: clone 2 + lookahead 200 top 5 re-planned, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200, top_k: 5, replan: true}, env_kwargs: {feedback: fallback}}
      - {name: model clone 0 + lookahead 200 top 5 re-planned, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 200, top_k: 5, replan: true}, env_kwargs: {feedback: fallback}}
      - {name: model clone 1 + lookahead 200 top 5 re-planned, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 200, top_k: 5, replan: true}, env_kwargs: {feedback: fallback}}
      - {name: model clone 2 + lookahead 200 top 5 re-planned, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 200, top_k: 5, replan: true}, env_kwargs: {feedback: fallback}}
      # the branch and bound stopped 10 segments after its first plan (GuidedPolicy improve): the
      # first-found beam's plan, made cheaper within a bounded time
      - {name: model clone 0 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model clone 1 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model clone 2 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      # the three model clones as one agent (wag_gym.evaluation.sb3.AgentEnsemble: their mean
      # probabilities), alone and with the same searches
      - {name: model ensemble, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2]}, env_kwargs: {feedback: open}}
      - {name: model ensemble + lookahead 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      # the open-loop plans replayed in closed loop: each segment of the plan made at reset solved
      # again from PyBullet's measured state (feedback: fallback), without re-planning
      - {name: planner-10 replayed closed loop, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: model clone 2 + branch and bound 60 top 3 replayed closed loop, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: fallback}}
    reference: planner-10
    # each policy's cost against the closed-loop re-planner's on the episodes both solve
    versus: [receding-10-fallback]
  nominal:
    title: Without mismatch (the default task), the joint tracking alone against the object feedback
    env: WholeArmGrasp-v0
    physics: pybullet
    task_seeds: []
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
      - {name: fixed-4 + object feedback, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}}
      - {name: planner-10 + object feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
      - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}
      - {name: exhaustive + object feedback, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
    reference: exhaustive

# planned vs executed object trajectories under the same mismatch draw: the planner's plan with
# the joint tracking alone ("open") and with the object feedback ("closed")
figure:
  env: WholeArmGraspDexterousMismatch-v0
  task_seed: null
  env_seed: 1
  open: {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
  closed: {name: planner-10 + object feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}

# --quick: a tiny run for the tests
quick:
  sections:
    mismatch:
      task_seeds: []
      env_seeds: [1]
      kind_params:
        planner: {it_max: 1}
        receding: {it_max: 1}
    nominal:
      kind_params:
        planner: {it_max: 1}
        exhaustive: {grid: 0.5}
  figure:
    open: {params: {it_max: 1}}
    closed: {params: {it_max: 1}}
