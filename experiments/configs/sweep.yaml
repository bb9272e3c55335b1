# The sweep benchmark of issue "sweeps on Ray" (python -m experiments.speed.sweep): the
# exhaustive search (0.25 s grid, the benchmark's `exhaustive` row) on the default task and the
# benchmark's 20 held-out tasks of the randomized family, executed in PyBullet, once serially in
# process and once as Ray tasks; the records must be identical and the Ray run faster.
# A benchmark config (experiments/configs/benchmark.yaml's format), read by the same loader.

env: WholeArmGrasp-v0
physics: pybullet
env_kwargs: {}
task_seeds: {start: 1000, stop: 1020}
policies:
  - {name: exhaustive, kind: exhaustive, params: {grid: 0.25}}
reference: exhaustive

# --quick: the tests' small sweep (two tasks besides the default, a coarse grid)
quick:
  task_seeds: [0, 1]
  kind_params:
    exhaustive: {grid: 0.5}
