# Per-link friction as a lever of the reachable set (python -m experiments.link_friction).
#
# records: the reachable-set study's records (read only; the study is not rerun). select: the
# draws to re-solve, by the study's least capability (unsolved: none of its levers). max_draws:
# the first so many of them in seed order (0: all). frictions: the per-link settings, proximal
# links 0 and 2 (a number, or draw: the draw's own mu, 0.1-0.4 in the wide family) and distal
# links 1 and 3 (docs/modeling.md §4 says why these values); controls: settings run only on the
# draws some setting of frictions solves (every link padded: the level, not the split). levers: capability keys of
# experiments.reachable_set.CAPABILITIES, tried in order until one solves the draw, with the
# study's settings from its records except overrides. sizing: how the run was sized (the table
# quotes it).
records: results/reachable_set/records.jsonl
select: [unsolved, event_decisions, redundancy, switch_on_move, regrasp]
max_draws: 0
frictions:
  - {name: padded distal, proximal: draw, distal: 0.6}
  - {name: padded distal + smooth proximal, proximal: 0.1, distal: 0.6}
controls:
  - {name: uniform 0.6, proximal: 0.6, distal: 0.6}
levers: [modes_grasps]
overrides: {modes_grasps: 4}
sizing: >-
  All 111 selected draws and both settings; (iii+) from the first 4 of the (ii) grasps
  (modes_grasps=4, the study's 8) with the study's 400 evaluations per grasp, so that the run fits
  40 min on one process of the 2-CPU machine, which another job shares. Timed before the run:
  the study's heaviest (iii+) draw (seed 48, 3200 evaluations in 24.8 s from 8 grasps) took
  6.5 s per setting from 4 grasps, deriving a setting's grasps 2.4 s and drawing the task
  1.2 s, for an estimate of about 30 min. With fewer grasps than the study's (iii+), a draw
  solved here is not solved by a larger search.

# --quick: a tiny run for the tests (deep-merged over the above): one draw that rolling solves in
# the study, so that the solved path and the control run too
quick: {select: [rolling_1], max_draws: 1, frictions: [{name: padded distal, proximal: draw, distal: 0.6}],
        overrides: {grasps: 1, modes_grid: 1.0, modes_grasps: 1, modes_grasps_max_evaluations: 20}}
