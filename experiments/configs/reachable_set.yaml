# The reachable set of the wide task family (python -m experiments.reachable_set).
#
# n_draws / seed0: the draws of wag_gym.envs.task_family.seeded_wide_task (seeds seed0 ..
# seed0 + n_draws - 1); torque_limit [N m], min_segment [s], max_segments: as the environment
# judges a plan (its defaults). (ii): rolling-only sequences on a rolling_grid [s] grid from the
# derived grasp and up to `grasps` further admissible grasps, chosen greedily in static-torque
# order at least grasp_delta [rad] apart in some joint; rolling_max_evaluations: budget per grasp.
# (iii): every mode sequence on a modes_grid [s] grid from the derived grasp, with a budget of
# modes_max_evaluations; (iii+): the same from the first modes_grasps grasps of (ii) (the derived
# one first), modes_grasps_max_evaluations per grasp. (iv)-(vi): the environment's decisions
# (baselines.search.decision_search) from the same grasps on the modes_grid,
# decision_max_evaluations per grasp and lever, with null_levels of the redundancy parameter
# (non-zero first: level 0 repeats lever (iv)'s plans).
n_draws: 200
seed0: 0
torque_limit: 30.0
min_segment: 0.1
max_segments: 10
rolling_grid: 0.25
grasps: 7
grasp_delta: 0.1
rolling_max_evaluations: 400
modes_grid: 0.25
modes_max_evaluations: 2000
modes_grasps: 8
modes_grasps_max_evaluations: 400
decision_max_evaluations: 600
null_levels: [-1.0, 1.0, 0.0]

# --quick: a tiny run for the tests (deep-merged over the above)
quick: {n_draws: 3, seed0: 13, grasps: 2, rolling_grid: 1.0, modes_grid: 1.0, modes_max_evaluations: 60,
        modes_grasps: 2, modes_grasps_max_evaluations: 30,
        decision_max_evaluations: 30}
