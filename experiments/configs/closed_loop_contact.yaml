# The closed loop under model-plant mismatch with the executor's contact feedback (python -m
# experiments.closed_loop --config experiments/configs/closed_loop_contact.yaml --out
# results/closed_loop_contact --ray --workers 2, issue 10).
#
# With the object-pose feedback and its integral action (experiments/configs/
# closed_loop_integral.yaml, g = 4, g_I = 20) lost contacts are most of the held-out agents'
# failures. Here the executor also closes each mode link's measured separation from the object
# (ExecutionSettings.contact_gain g_c = 50 /s, wag_gym/sim/executor.py), the gain that
# experiments/configs/contact_gain_mismatch.yaml picks on the tier's train split (the smallest
# with the most successes). The same tasks, draws and policies as closed_loop_integral.yaml's
# g_I = 20 rows (the default task and the tier's 28 held-out tasks, 3 draws each, task N's own),
# which are the comparison without the contact feedback (results/closed_loop_integral).

sections:
  mismatch:
    title: Under model-plant mismatch, with the contact feedback (default task and the tier's held-out tasks)
    env: WholeArmGraspDexterousMismatch-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}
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
      - {name: model ensemble + lookahead 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
    reference: planner-10
    # each policy's cost against the closed-loop re-planner's on the episodes both solve
    versus: [receding-10-fallback]
  nominal:
    title: Without mismatch (the default task), the object-pose feedback with and without the contact feedback
    env: WholeArmGrasp-v0
    physics: pybullet
    task_seeds: []
    policies:
      - {name: fixed-4 + object feedback, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
      - {name: fixed-4 + contact feedback, kind: fixed, params: {n_segments: 4}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
      - {name: planner-10 + object feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
      - {name: planner-10 + contact feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
      - {name: exhaustive + object feedback, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
      - {name: exhaustive + contact feedback, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
      # the closed loop (each segment planned from PyBullet's measured state) with the same
      # executor: issue 10's no-mismatch target against the open loop's rows above
      - {name: fixed-4 + contact feedback closed loop, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: closed, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
      - {name: planner-10 + contact feedback closed loop, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: closed, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
      - {name: exhaustive + contact feedback closed loop, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {feedback: closed, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
    reference: exhaustive + object feedback

# planned vs executed object trajectories under the same mismatch draw: the planner's plan with
# the object-pose feedback and its integral action ("open") and with the contact feedback too
# ("closed"), on held-out task 26's first draw (its seed 27000: task N's own), where the first
# loses link 0's contact at t = 0.15 s (results/closed_loop_integral)
figure:
  env: WholeArmGraspDexterousMismatch-v0
  task_seed: 26
  env_seed: 27000
  open: {name: planner-10 + object feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0}}}
  closed: {name: planner-10 + contact feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}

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
