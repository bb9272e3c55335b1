# The benchmark of WholeArmGrasp-v0 (python -m experiments.benchmark, the README's main job).
#
# Every baseline (baselines/policies.py) and the shipped pretrained agents (agents/pretrained/,
# kind `agent`) run through the one harness (wag_gym/evaluation/harness.py) on the default task
# (the paper's) and on the seeded tasks of the randomized family; costs are the executed torque
# costs (eq. 31) in PyBullet. Entries with `seeds` run once per seed (a fresh policy per seed).

env: WholeArmGrasp-v0
physics: pybullet
env_kwargs: {}

# task seeds of the randomized family (wag_gym.envs.task_family.seeded_task): 1000..1019, held
# out from every agent's training (the randomized variants train on the pool 0..63, `task_pool`,
# and evaluate during training on 10000..10009, `eval.task_seed_start`)
task_seeds: {start: 1000, stop: 1020}

policies:
  - {name: random, kind: random, seeds: [0, 1, 2, 3, 4]}
  - {name: fixed, kind: fixed, params: {n_segments: 1}}
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: greedy, kind: greedy, params: {grid: 0.25, horizons: [1, 2, 4]}}
  - {name: planner-2, kind: planner, params: {it_max: 2}, seeds: [0, 1, 2, 3, 4]}
  - {name: planner-10, kind: planner, params: {it_max: 10}, seeds: [0, 1, 2, 3, 4]}
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}
  # receding horizon: the planner re-plans from PyBullet's measured state at every decision
  # (the closed loop, feedback: closed) and executes only its first decision
  - {name: receding-10, kind: receding, params: {it_max: 10}, env_kwargs: {feedback: closed}}
  # The shipped agents, one per trainable env variant: the best algorithm and seed of the
  # training profile (experiments/configs/training_profile.yaml) on that variant, acting on
  # WholeArmGrasp-v0 through their own encoding (wag_gym.evaluation.sb3.SB3Policy).
  - {name: agent-discrete, kind: agent, params: {pretrained: WholeArmGraspDiscrete-v0}}
  - {name: agent-box, kind: agent, params: {pretrained: WholeArmGraspBox-v0}}
  - {name: agent-random-discrete, kind: agent, params: {pretrained: WholeArmGraspRandomDiscrete-v0}}
  - {name: agent-random-box, kind: agent, params: {pretrained: WholeArmGraspRandomBox-v0}}

# the policy the others are compared against (cost ratio on the tasks both solve)
reference: exhaustive

# figures (a)-(c) for the default task: the planner run drawn (the paper's it_max = 2)
figures:
  planner: {it_max: 2, seed: 3}

# optional: at most this many seeds per policy, and parameters forced on every policy of a kind
max_seeds: null
kind_params: {}

# --quick: a tiny run for the tests (deep-merged over the above)
quick:
  task_seeds: [0, 1]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
    receding: {it_max: 1}
    exhaustive: {grid: 0.5}
    greedy: {grid: 0.5, horizons: [1]}
  figures:
    planner: {it_max: 1, seed: 3}
