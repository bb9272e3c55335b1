# The benchmark of WholeArmGrasp-v0 (python -m agents.benchmark, the README's main job).
#
# The baselines of baselines/configs/default.yaml and the shipped pretrained agents
# (agents/pretrained/, kind `agent`) run through the same harness (baselines/harness.py) on the
# default task (the paper's) and on the seeded tasks of the randomized family; costs are the
# executed torque costs (eq. 31) in PyBullet. Entries with `seeds` run once per seed.

env: WholeArmGrasp-v0
physics: pybullet
env_kwargs: {}

# task seeds of the randomized family (wag_gym.envs.tasks.seeded_task): 1000..1019, held out
# from every agent's training (the randomized variants train on the pool 0..63, `task_pool`, and
# evaluate during training on 10000..10009, `eval.task_seed_start`)
task_seeds: {start: 1000, stop: 1020}

baselines:
  - {name: random, kind: random, seeds: [0, 1, 2, 3, 4]}
  - {name: fixed, kind: fixed, params: {n_segments: 1}}
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: greedy, kind: greedy, params: {grid: 0.25, horizons: [1, 2, 4]}}
  - {name: planner-2, kind: planner, params: {it_max: 2}, seeds: [0, 1, 2, 3, 4]}
  - {name: planner-10, kind: planner, params: {it_max: 10}, seeds: [0, 1, 2, 3, 4]}
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}
  # The shipped agents, one per trainable env variant: the best algorithm and seed of the --full
  # profile (agents/configs/full.yaml, agents/full.py) on that variant, acting through the
  # variant's own encoding on WholeArmGrasp-v0 (baselines.harness.SB3Policy).
  - {name: agent-discrete, kind: agent, params: {run: agents/pretrained/WholeArmGraspDiscrete-v0}}
  - {name: agent-box, kind: agent, params: {run: agents/pretrained/WholeArmGraspBox-v0}}
  - {name: agent-random-discrete, kind: agent,
     params: {run: agents/pretrained/WholeArmGraspRandomDiscrete-v0}}
  - {name: agent-random-box, kind: agent, params: {run: agents/pretrained/WholeArmGraspRandomBox-v0}}

# the baseline the others are compared against (cost ratio on the tasks both solve)
reference: exhaustive

# figures (a)-(c) for the default task: the planner run drawn (the paper's it_max = 2)
figures:
  planner: {it_max: 2, seed: 3}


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
