# Baselines benchmark of WholeArmGrasp-v0 (python -m baselines.run_all).
#
# Every baseline runs through the same harness (baselines/harness.py) on the default task (the
# paper's) and on the seeded tasks of the randomized family; costs are the executed torque costs
# (eq. 31) in PyBullet. Baselines with `seeds` run once per seed (a fresh policy per seed).

env: WholeArmGrasp-v0
physics: pybullet
env_kwargs: {}

# task seeds of the randomized family (wag_gym.envs.tasks.seeded_task): 0..19
task_seeds: {start: 0, stop: 20}

baselines:
  - {name: random, kind: random, seeds: [0, 1, 2, 3, 4]}
  - {name: fixed, kind: fixed, params: {n_segments: 1}}
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: greedy, kind: greedy, params: {grid: 0.25, horizons: [1, 2, 4]}}
  - {name: planner-2, kind: planner, params: {it_max: 2}, seeds: [0, 1, 2, 3, 4]}
  - {name: planner-10, kind: planner, params: {it_max: 10}, seeds: [0, 1, 2, 3, 4]}
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}

# the baseline the others are compared against (cost ratio on the tasks both solve)
reference: exhaustive

# figures (a)-(c) for the default task: the planner run drawn (the paper's it_max = 2)
figures:
  planner: {it_max: 2, seed: 3}

# paper reproduction (baselines/paper.py), written next to the baselines' output
paper: {step: 0.1, it_max: 10, seeds: [0, 1, 2, 3, 4], graph_it_max: 2, graph_seed: 3,
        exhaustive_grid: 0.25}

# --quick: a tiny run for the tests
quick:
  task_seeds: [0, 1]
  max_seeds: 1
  params:
    planner: {it_max: 1}
    exhaustive: {grid: 0.5}
    greedy: {grid: 0.5, horizons: [1]}
  figures:
    planner: {it_max: 1, seed: 3}
  paper: {step: 0.5, it_max: 1, seeds: [0], graph_it_max: 1, graph_seed: 3,
          exhaustive_grid: 0.5}
