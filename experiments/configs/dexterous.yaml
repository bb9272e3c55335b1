# The benchmark on the dexterous tier (python -m experiments.benchmark --config
# experiments/configs/dexterous.yaml --out results/dexterous).
#
# The tier (wag_gym/envs/data/dexterous_tier.json, built by python -m experiments.dexterous_tier
# from the reachable-set study): wide-family tasks that no rolling-only plan solves from any grasp
# tried, plus at most a third of rolling-solvable tasks for contrast. Every baseline runs on the
# tier's env (event decisions and the null-space parameter on) through the one harness, in
# PyBullet, on the default task and the tier's held-out split (never trained on).
# `--physics model` runs the same episodes on the analytic model alone (what the plans reach
# before execution): results/dexterous_model.

env: WholeArmGraspDexterous-v0
physics: pybullet
env_kwargs: {}

task_seeds: held_out

policies:
  - {name: random, kind: random, seeds: [0, 1, 2, 3, 4]}
  - {name: fixed, kind: fixed, params: {n_segments: 1}}
  - {name: fixed-4, kind: fixed, params: {n_segments: 4}}
  - {name: greedy, kind: greedy, params: {grid: 0.25, horizons: [1, 2, 4]}}
  - {name: planner-2, kind: planner, params: {it_max: 2}, seeds: [0, 1, 2]}
  - {name: planner-10, kind: planner, params: {it_max: 10}, seeds: [0, 1, 2]}
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25, max_evaluations: 8000}}
  # the same search with the simulator in the loop: a complete plan counts only when it also
  # reaches the goal rehearsed in a nominal PyBullet world of the task (baselines.search.Rehearsal)
  - {name: exhaustive-rehearsed, kind: exhaustive, params: {grid: 0.25, max_evaluations: 8000, rehearse: true}}
  # the shipped agent of the tier (python -m agents.train --algo maskable_ppo --env-id
  # WholeArmGraspDexterousDiscrete-v0 --timesteps 30000 --n-envs 2 --seed 0, then
  # python -m agents.ship on the run), acting through its Discrete(240) encoding
  - {name: agent-dexterous-discrete, kind: agent, params: {pretrained: WholeArmGraspDexterousDiscrete-v0}}

reference: exhaustive

figures:
  planner: {it_max: 2, seed: 3}

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0, 1]
  max_seeds: 1
  kind_params:
    planner: {it_max: 1}
    exhaustive: {grid: 0.5, max_evaluations: 300}
    greedy: {grid: 0.5, horizons: [1]}
  figures:
    planner: {it_max: 1, seed: 3}
