# The closed loop under model-plant mismatch (python -m experiments.closed_loop, issue 10).
#
# Section `mismatch`: the dexterous tier's env in PyBullet with a plant drawn per episode
# (WholeArmGraspDexterousMismatch-v0: feedback closed, mismatch on; wag_gym/envs/mismatch.py),
# 3 mismatch draws (reset seeds) per task, each task its own, on the default task and the
# tier's held-out split.
# The zero-decision plan and the open-loop replays of the planner and exhaustive plans run with
# `feedback: open` (today's execution); `-closed` rows execute the same decisions from the
# measured state; the receding-horizon planner re-plans from the measured state at every
# decision. `-fallback` rows run with `feedback: fallback`: closed loop, except that a segment the
# model refuses from the measured state is planned from the model's planned state (open loop
# for that segment; wag_gym.envs.WholeArmGraspEnv, *Closed loop*). Section `nominal`: the paper's
# task without mismatch, every policy open and closed (the closed loop should reproduce today's
# open-loop execution: success and cost within 2 %).
#
# The committed table (results/closed_loop/table.md, 968 episodes) is the full run in three parts
# on the 2-core machine with --ray --workers 2: 530 episodes in 2138 s at ac737c9, then --resume
# for the fallback and rehearsed rows (350 episodes, 1762 s) and the max_segment rows (88, 672 s);
# closed_loop_small.yaml is a smaller run of it.

sections:
  mismatch:
    title: Under model-plant mismatch (default task and the tier's held-out tasks)
    env: WholeArmGraspDexterousMismatch-v0
    physics: pybullet
    task_seeds: held_out
    env_seeds: [0, 1, 2]
    env_seed_stride: 1000  # task N's draws are 1000 (N + 1) + 0, 1, 2: its own, in any subset
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: fixed-4-closed, kind: fixed, params: {n_segments: 4}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
      - {name: planner-10-closed, kind: planner, params: {it_max: 10, seed: 0}}
      - {name: exhaustive, kind: exhaustive, params: {grid: 0.25, max_evaluations: 8000}, env_kwargs: {feedback: open}}
      - {name: receding-10, kind: receding, params: {it_max: 10, seed: 0}}
      - {name: fixed-4-fallback, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: fallback}}
      - {name: planner-10-fallback, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      # the same, executing at most 0.25 s of each plan before re-planning (more feedback)
      - {name: receding-10-fallback-0.25s, kind: receding, params: {it_max: 10, seed: 0, max_segment: 0.25}, env_kwargs: {feedback: fallback}}
      # the exhaustive search with the simulator in the loop (rehearsed in a nominal PyBullet
      # world: the planner never sees the draw), replayed open loop
      - {name: exhaustive-rehearsed, kind: exhaustive, params: {grid: 0.25, max_evaluations: 8000, rehearse: true}, env_kwargs: {feedback: open}}
    reference: exhaustive
  nominal:
    title: Without mismatch (the default task), open against closed loop
    env: WholeArmGrasp-v0
    physics: pybullet
    task_seeds: []
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
      - {name: fixed-4-closed, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: closed}}
      - {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}}
      - {name: planner-10-closed, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: closed}}
      - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}
      - {name: exhaustive-closed, kind: exhaustive, params: {grid: 0.25}, env_kwargs: {feedback: closed}}
      - {name: receding-10-open, kind: receding, params: {it_max: 10, seed: 0}}
      - {name: receding-10, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: closed}}
      - {name: fixed-4-fallback, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: fallback}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: receding-10-fallback-0.25s, kind: receding, params: {it_max: 10, seed: 0, max_segment: 0.25}, env_kwargs: {feedback: fallback}}
    reference: exhaustive

# planned vs executed object trajectories, open loop against closed loop, same mismatch draw
figure:
  env: WholeArmGraspDexterousMismatch-v0
  task_seed: null
  env_seed: 1
  open: {name: planner-10, kind: planner, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: open}}
  closed: {name: receding-10, kind: receding, params: {it_max: 10, seed: 0}}

# --quick: a tiny run for the tests
quick:
  sections:
    mismatch:
      task_seeds: []
      env_seeds: [1]
      kind_params:
        planner: {it_max: 1}
        receding: {it_max: 1}
        exhaustive: {grid: 0.5, max_evaluations: 200}
    nominal:
      kind_params:
        planner: {it_max: 1}
        receding: {it_max: 1}
        exhaustive: {grid: 0.5}
  figure:
    open: {params: {it_max: 1}}
    closed: {params: {it_max: 1}}
