# The closed loop under model-plant mismatch with the released squeeze relief and damped least
# squares in the feedback's joint motions (python -m experiments.closed_loop --config
# experiments/configs/closed_loop_damped.yaml --out results/closed_loop_damped --ray --workers
# 2, issue 10).
#
# closed_loop_relief.yaml's executor, draws and policies with feedback_damping lambda = 0.005 m,
# the value feedback_damping_mismatch.yaml picks on the train split (wag_gym/sim/executor.py):
# without it one held-out draw of task 54 drives a whole-arm mode through a singular
# configuration, and every policy's cost there is ten times the usual. Beside them the bound
# the agents are cloned from: the cheapest plan over the Discrete encoding's own actions (5
# time bins, null levels -1/0/1, 3000 segments: clone_agent.yaml's expert), replayed open loop,
# the cost an agent that imitated its teacher perfectly would execute. closed_loop_relief.yaml's
# closed-loop replays of the agents' plans are left out (they lost episodes there).

sections:
  mismatch:
    title: Under model-plant mismatch, released relief and damped feedback (default task and the tier's held-out tasks)
    env: WholeArmGraspDexterousMismatch-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}
    task_seeds: held_out
    env_seeds: [0, 1, 2]
    env_seed_stride: 1000
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: encoding bound, kind: exhaustive, params: {fractions: [1.0, 0.75, 0.5, 0.25, 0.0], null_levels: [-1.0, 0.0, 1.0], max_evaluations: 3000}, env_kwargs: {feedback: open}}
      - {name: model ensemble + lookahead 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
    reference: planner-10
    versus: [receding-10-fallback]
  nominal:
    title: Without mismatch (the default task), open against closed loop, released relief and damped feedback
    env: WholeArmGrasp-v0
    physics: pybullet
    env_kwargs: {execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}
    task_seeds: []
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}}
      - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}
      - {name: fixed-4 closed loop, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: closed}}
      - {name: planner-10 closed loop, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: closed}}
      - {name: exhaustive closed loop, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {feedback: closed}}
    reference: fixed-4

# planned vs executed object trajectories on the draw of task 54 that drives the undamped
# feedback through a singular configuration: the encoding bound's plan without and with the
# damping
figure:
  env: WholeArmGraspDexterousMismatch-v0
  task_seed: 54
  env_seed: 55000
  open: {name: encoding bound + undamped feedback, kind: exhaustive, params: {fractions: [1.0, 0.75, 0.5, 0.25, 0.0], null_levels: [-1.0, 0.0, 1.0], max_evaluations: 3000}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873}}}
  closed: {name: encoding bound + damped feedback, kind: exhaustive, params: {fractions: [1.0, 0.75, 0.5, 0.25, 0.0], null_levels: [-1.0, 0.0, 1.0], max_evaluations: 3000}, env_kwargs: {feedback: open, execution_settings: {object_gain: 4.0, object_integral_gain: 20.0, contact_gain: 50.0, force_gain: 0.003, relief_position_limit: 0.001, relief_angle_limit: 0.00873, feedback_damping: 0.005}}}

# --quick: a tiny run for the tests
quick:
  sections:
    mismatch:
      task_seeds: []
      env_seeds: [1]
      kind_params:
        planner: {it_max: 1}
        receding: {it_max: 1}
        exhaustive: {max_evaluations: 40}
    nominal:
      kind_params:
        planner: {it_max: 1}
        exhaustive: {grid: 0.5}
  figure:
    open: {params: {max_evaluations: 40}}
    closed: {params: {max_evaluations: 40}}
