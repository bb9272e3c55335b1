# The dexterous tier (python -m experiments.dexterous_tier), built from the reachable-set
# study's records (results/reachable_set/records.jsonl; its settings come with them).
#
# verify_grasps / verify_delta: the rolling-only check from up to verify_grasps further
# admissible grasps, at least verify_delta [rad] apart in some joint (the study's (ii) used 7 at
# 0.1 rad). search_grid [s] / search_max_evaluations / null_levels: the check that the tier's
# env (env_kwargs: the decisions of the WholeArmGraspDexterous* ids) solves the task from its
# grasp (baselines.search.decision_search, first plan found). rolling_fraction: at most this
# fraction of the tier is rolling-solvable (contrast). held_out_every: every n-th task of each
# kind, in seed order, is held out. max_candidates: at most this many dexterous candidates.
verify_grasps: 24
verify_delta: 0.05
search_grid: 0.25
search_max_evaluations: 4000
null_levels: [-1.0, 1.0, 0.0]
env_kwargs: {event_rule: decide, redundancy: true}
rolling_fraction: 0.3333
held_out_every: 2
max_candidates: 1000

# --quick: a tiny run for the tests (deep-merged over the above)
quick: {verify_grasps: 1, search_max_evaluations: 200, max_candidates: 2}
