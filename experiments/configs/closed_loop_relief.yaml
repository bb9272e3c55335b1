# The closed loop under model-plant mismatch with the squeeze relief and its release (python -m
# experiments.closed_loop --config experiments/configs/closed_loop_relief.yaml --out
# results/closed_loop_relief --ray --workers 2, issue 10).
#
# closed_loop_contact.yaml's executor (g = 4, g_I = 20, g_c = 50) with the squeeze relief at
# g_f = 3e-3 m/(N s), released once the object is 1 mm or 0.5 deg off the plan
# (relief_release_mismatch.yaml, wag_gym/sim/executor.py): without mismatch the relief brings
# the closed loop within 2 % of the open loop (results/segment_costs_force), and the release
# gives a drawn plant back its squeeze. The same held-out draws as closed_loop_contact.yaml.

sections:
  mismatch:
    title: Under model-plant mismatch, with the released squeeze relief (default task and the tier's held-out tasks)
    env: WholeArmGraspDexterousMismatch-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}}
    task_seeds: held_out
    env_seeds: [0, 1, 2]
    env_seed_stride: 1000
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: model ensemble + lookahead 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      # the agents' plans of reset replayed in closed loop: each of the plan's decisions solved
      # from PyBullet's measured state where the model admits it, else from the plan's own
      # (the re-planner's feedback, without its re-planning; the decision time is unchanged)
      - {name: model ensemble + lookahead 60 top 3 replayed closed loop, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: fallback}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10 replayed closed loop, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: fallback}}
      - {name: model ensemble + branch and bound 60 top 3 replayed closed loop, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: fallback}}
    reference: planner-10
    versus: [receding-10-fallback]
  nominal:
    title: Without mismatch (the default task), open against closed loop, with the released squeeze relief
    env: WholeArmGrasp-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}}
    task_seeds: []
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}}
      - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}
      - {name: fixed-4 closed loop, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: closed}}
      - {name: planner-10 closed loop, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: closed}}
      - {name: exhaustive closed loop, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {feedback: closed}}
    reference: fixed-4

# planned vs executed object trajectories under closed_loop_contact.yaml's figure draw: the
# planner's plan with the contact feedback, without and with the released relief
figure:
  env: WholeArmGraspDexterousMismatch-v0
  task_seed: 26
  env_seed: 27000
  open: {name: planner-10 + contact feedback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0}}}
  closed: {name: planner-10 + released relief, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}}}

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
