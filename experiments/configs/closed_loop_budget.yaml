# The agents' decision-time budget under model-plant mismatch: the cloned ensemble's search
# over its own actions at budgets from 30 to 1200 segments, against the closed-loop re-planner
# (python -m experiments.closed_loop --config experiments/configs/closed_loop_budget.yaml --out
# results/closed_loop_budget --ray --workers 2, issue 10).
#
# closed_loop_damped.yaml's executor, draws, re-planner and agents (runs/clone_agent of
# clone_agent.yaml), with the ensemble's branch and bound over its 2, 3 and 5 most probable
# actions per decision at more budgets: how the agent's cost against the re-planner's falls as
# its decision time grows, beside the segments each search solved (the decision time is about
# the segments times the time of one segment solve, so a budget in time is one in segments),
# up to the plans they are cloned from (the encoding bound: 3000 segments over all actions).
# The issue's target is a cost within 5 % of the re-planner's at a hundredth of its decision
# time. The figure: task 26, the held-out task that carries most of the agents' excess cost in
# closed_loop_damped, the encoding bound (the agents' teacher, 5 time bins) against the
# re-planner's continuous switching times on the same mismatch draw.

sections:
  mismatch:
    title: The agents' search budget under model-plant mismatch (default task and the tier's held-out tasks)
    env: WholeArmGraspDexterousMismatch-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}
    task_seeds: held_out
    env_seeds: [0, 1, 2]
    env_seed_stride: 1000
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: encoding bound, kind: exhaustive, params: {fractions: [1.0, 0.75, 0.5, 0.25, 0.0], null_levels: [-1.0, 0.0, 1.0], max_evaluations: 3000}, env_kwargs: {feedback: open}}
      - {name: model ensemble + lookahead 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 2, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 2, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 120 top 2, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 120, top_k: 2, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 30 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 30, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 120 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 120, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 240 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 240, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 600 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 600, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 240 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 240, top_k: 5, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 600 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 600, top_k: 5, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 1200 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 1200, top_k: 5, first_found: false}, env_kwargs: {feedback: open}}
    reference: receding-10-fallback
    versus: [receding-10-fallback]

# issue 10's agent targets, drawn in versus_mismatch.png: within 5 % of the re-planner's cost, at
# 100 times less decision time, with at least 90 % success on the held-out episodes
targets: {cost_ratio: 1.05, times_faster: 100, success: 0.9}

figure:
  env: WholeArmGraspDexterousMismatch-v0
  task_seed: 26
  env_seed: 27000
  open: {name: encoding bound, kind: exhaustive, params: {fractions: [1.0, 0.75, 0.5, 0.25, 0.0], null_levels: [-1.0, 0.0, 1.0], max_evaluations: 3000}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}}
  closed: {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}}

# --quick: a tiny run for the tests
quick:
  sections:
    mismatch:
      task_seeds: []
      env_seeds: [1]
      kind_params:
        receding: {it_max: 1}
        exhaustive: {max_evaluations: 40}
  figure:
    open: {params: {max_evaluations: 40}}
    closed: {params: {it_max: 1}}
