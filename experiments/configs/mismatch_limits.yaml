# What limits the closed loop under model-plant mismatch (python -m experiments.mismatch_limits),
# on the draws of experiments/configs/closed_loop.yaml: the default task and the tier's
# held-out tasks, 3 plant draws each (task N's env seeds are 1000 (N + 1) + 0, 1, 2).
#
# 1. What the plants admit: the tier's decision search in the model on each episode's task as
# the drawn plant has it. variants: the model with the plant's values of `fields`
# (object_mass, object_inertia, mu; the link radius stays nominal); `nominal` (no fields) is the
# tier's own check; the variant with the most fields is the bound the policies are compared
# against. grid / max_evaluations / null_levels: the closed-loop table's `exhaustive` search
# (first plan found). compare: records files of runs on the same draws.
#
# 2. What breaks the execution: execution.policy (planner it_max 2: 0.8 s per task) in PyBullet
# on the held-out tasks under each plant (a fixed plant: one quantity at its range's edge,
# wag_gym/envs/mismatch.py; `drawn`: the episodes' own draws) with each execution (feedback:
# open, closed or fallback, the env's `feedback`; the executor's PD gains: 150 / 3 are the
# defaults of wag_gym.sim.executor.ExecutionSettings).
env: WholeArmGraspDexterousMismatch-v0
task_seeds: held_out
include_default: true
env_seeds: [0, 1, 2]
env_seed_stride: 1000
grid: 0.25
max_evaluations: 8000
null_levels: [-1.0, 1.0, 0.0]
variants:
  - {name: nominal, fields: []}
  - {name: friction, fields: [mu]}
  - {name: mass, fields: [object_mass, object_inertia]}
  - {name: plant, fields: [object_mass, object_inertia, mu]}
compare:
  - results/closed_loop/records_mismatch.csv
  - results/mismatch_agents/records.csv
execution:
  policy: {kind: planner, params: {it_max: 2, seed: 0}}
  plants:
    - {name: none}
    - {name: mass -15 %, object_mass_scale: 0.85}
    - {name: mass +15 %, object_mass_scale: 1.15}
    - {name: friction -25 %, mu_scale: 0.75}
    - {name: friction +25 %, mu_scale: 1.25}
    - {name: radius -2 mm, link_radius_offset: -0.002}
    - {name: radius +2 mm, link_radius_offset: 0.002}
    - {name: damping and noise, joint_damping: [0.05, 0.05, 0.05, 0.05], torque_noise_relative: 0.02, torque_noise_absolute: 0.05, noise_seed: 3}
    - {name: drawn, drawn: true}
  executions:
    - {name: open kp150, feedback: open, kp: 150.0, kd: 3.0}
    - {name: closed kp150, feedback: closed, kp: 150.0, kd: 3.0}
    - {name: open kp1000, feedback: open, kp: 1000.0, kd: 10.0}
    - {name: closed kp1000, feedback: closed, kp: 1000.0, kd: 10.0}
    - {name: fallback kp150, feedback: fallback, kp: 150.0, kd: 3.0}
    - {name: fallback kp1000, feedback: fallback, kp: 1000.0, kd: 10.0}

# --quick: a tiny run for the tests
quick:
  task_seeds: [1]
  include_default: false
  env_seeds: [0]
  max_evaluations: 150
  variants:
    - {name: nominal, fields: []}
    - {name: plant, fields: [object_mass, object_inertia, mu]}
  compare: []
  execution:
    policy: {kind: planner, params: {it_max: 1, seed: 0}}
    plants:
      - {name: none}
      - {name: drawn, drawn: true}
    executions:
      - {name: open kp150, feedback: open, kp: 150.0, kd: 3.0}
