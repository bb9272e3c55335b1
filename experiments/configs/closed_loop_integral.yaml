# The closed loop under model-plant mismatch with the object-pose feedback's integral action
# (python -m experiments.closed_loop --config experiments/configs/closed_loop_integral.yaml --out
# results/closed_loop_integral --ray --workers 2, issue 10).
#
# experiments/configs/closed_loop_feedback.yaml runs the proportional feedback (object_gain 4);
# there the agents that meet issue 10's cost and time parts miss four held-out episodes by goal
# errors of 1.01-1.18 degrees. Here the executor also integrates the pose error within each
# segment (object_integral_gain g_I = 20 /s, wag_gym/sim/executor.py), the gain that
# experiments/configs/object_integral_gain_mismatch.yaml picks on the tier's train split (the
# smallest with the most successes). The same tasks and draws as closed_loop_feedback.yaml (the
# default task and the tier's 28 held-out tasks, 3 draws each, task N's own), and the policies
# that table compares: the zero-decision plan, the planner replayed open loop, the re-planner and
# the model clones' searches (runs/clone_agent, experiments/configs/clone_agent.yaml), each
# planning at reset in the model and replaying open loop; each also with g_I = 0, the comparison
# on this host with these clones (runs/clone_agent was rebuilt after closed_loop_feedback's run).

sections:
  mismatch:
    title: Under model-plant mismatch, with the object-pose feedback's integral action (default task and the tier's held-out tasks)
    env: WholeArmGraspDexterousMismatch-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}
    task_seeds: held_out
    env_seeds: [0, 1, 2]
    env_seed_stride: 1000
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: model clone 0 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model clone 1 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model clone 2 + branch and bound 60 top 3 improving 10, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open}}
      - {name: model ensemble, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2]}, env_kwargs: {feedback: open}}
      - {name: model ensemble + lookahead 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      # the same policies with the proportional feedback alone (g_I = 0), on this host and with
      # these clones: the comparison that isolates the integral action
      - {name: fixed-4 (g_I 0), kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: planner-10 (g_I 0), kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: receding-10-fallback (g_I 0), kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback, execution_settings: {object_gain: 4.0}}}
      - {name: model clone 0 + branch and bound 60 top 3 improving 10 (g_I 0), kind: agent, params: {run: runs/clone_agent/seed_0, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: model clone 1 + branch and bound 60 top 3 improving 10 (g_I 0), kind: agent, params: {run: runs/clone_agent/seed_1, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: model clone 2 + branch and bound 60 top 3 improving 10 (g_I 0), kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: model clone 2 + lookahead 200 top 5 (g_I 0), kind: agent, params: {run: runs/clone_agent/seed_2, lookahead: 200, top_k: 5}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: model ensemble (g_I 0), kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2]}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: model ensemble + lookahead 60 top 3 (g_I 0), kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10 (g_I 0), kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
      - {name: model ensemble + branch and bound 60 top 3 (g_I 0), kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0}}}
    reference: planner-10
    # each policy's cost against the closed-loop re-planner's on the episodes both solve
    versus: [receding-10-fallback, receding-10-fallback (g_I 0)]
  nominal:
    title: Without mismatch (the default task), the proportional feedback against the integral action
    env: WholeArmGrasp-v0
    physics: pybullet
    task_seeds: []
    policies:
      - {name: fixed-4 + object feedback, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
      - {name: fixed-4 + integral action, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
      - {name: planner-10 + object feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
      - {name: planner-10 + integral action, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
      - {name: exhaustive + object feedback, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {execution_settings: {object_gain: 4.0}}}
      - {name: exhaustive + integral action, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
    reference: exhaustive + object feedback

# planned vs executed object trajectories under the same mismatch draw: the planner's plan with
# the joint tracking alone ("open") and with the integral action ("closed")
figure:
  env: WholeArmGraspDexterousMismatch-v0
  task_seed: null
  env_seed: 1
  open: {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
  closed: {name: planner-10 + integral action, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}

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
