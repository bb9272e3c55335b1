# Issue 14's agent targets in one figure (python -m experiments.speed.tradeoff, writing
# results/decision_time/tradeoff.png and tradeoff.md): each agent's success and executed cost on
# the tier's held-out tasks in PyBullet with the object feedback (results/dexterous_feedback),
# against its decision time per task on one quiet core (results/decision_time: clones.json and
# ensemble.json, made by python -m experiments.speed.decisions with the commands they record),
# as times below that run's planner-10. Nothing is run.

benchmark: results/dexterous_feedback/summary.json
task_set: 28 held_out tier tasks
# the benchmark row of the paper's planner at it_max 10: the cost the agent must not exceed
planner: planner-10
timings:
  clones: results/decision_time/clones.json
  ensemble: results/decision_time/ensemble.json
success_target: 0.9
cost_target: 1.05
ratio_target: 100
points:
  - {policy: fixed-4, timing: ensemble, label: "warm-up (fixed-4)", family: "fixed-4 (zero decisions)", search: "alone"}
  - {policy: model clone 0 + lookahead 200 top 5, timing: clones, label: "runs/clone_agent/seed_0 + lookahead 200 (top 5)", family: "model clones (runs/clone_agent)", search: "lookahead, beam (top 5 in 200, top 3 in 60)"}
  - {policy: model clone 0 + branch and bound 60 top 3, timing: ensemble, label: "runs/clone_agent/seed_0 + branch and bound 60 (top 3)", family: "model clones (runs/clone_agent)", search: "branch and bound 60, top 3"}
  - {policy: model clone 0 + branch and bound 60 top 3 improving 10, timing: ensemble, label: "runs/clone_agent/seed_0 + branch and bound 60 (top 3, improving 10)", family: "model clones (runs/clone_agent)", search: "branch and bound 60, top 3, improving 10"}
  - {policy: model clone 1 + lookahead 200 top 5, timing: clones, label: "runs/clone_agent/seed_1 + lookahead 200 (top 5)", family: "model clones (runs/clone_agent)", search: "lookahead, beam (top 5 in 200, top 3 in 60)"}
  - {policy: model clone 1 + branch and bound 60 top 3, timing: ensemble, label: "runs/clone_agent/seed_1 + branch and bound 60 (top 3)", family: "model clones (runs/clone_agent)", search: "branch and bound 60, top 3"}
  - {policy: model clone 1 + branch and bound 60 top 3 improving 10, timing: ensemble, label: "runs/clone_agent/seed_1 + branch and bound 60 (top 3, improving 10)", family: "model clones (runs/clone_agent)", search: "branch and bound 60, top 3, improving 10"}
  - {policy: model clone 2 + lookahead 200 top 5, timing: clones, label: "runs/clone_agent/seed_2 + lookahead 200 (top 5)", family: "model clones (runs/clone_agent)", search: "lookahead, beam (top 5 in 200, top 3 in 60)"}
  - {policy: model clone 2 + branch and bound 60 top 3, timing: ensemble, label: "runs/clone_agent/seed_2 + branch and bound 60 (top 3)", family: "model clones (runs/clone_agent)", search: "branch and bound 60, top 3"}
  - {policy: model clone 2 + branch and bound 60 top 3 improving 10, timing: ensemble, label: "runs/clone_agent/seed_2 + branch and bound 60 (top 3, improving 10)", family: "model clones (runs/clone_agent)", search: "branch and bound 60, top 3, improving 10"}
  - {policy: grasp clone 0, timing: clones, label: "runs/clone_agent_grasps/seed_0", family: "grasp clones (runs/clone_agent_grasps)", search: "alone"}
  - {policy: grasp clone 0 + lookahead 20, timing: clones, label: "runs/clone_agent_grasps/seed_0 + lookahead 20", family: "grasp clones (runs/clone_agent_grasps)", search: "lookahead 20"}
  - {policy: grasp clone 0 + lookahead 200 top 5, timing: clones, label: "runs/clone_agent_grasps/seed_0 + lookahead 200 (top 5)", family: "grasp clones (runs/clone_agent_grasps)", search: "lookahead, beam (top 5 in 200, top 3 in 60)"}
  - {policy: grasp clone 0 + branch and bound 60 top 3, timing: clones, label: "runs/clone_agent_grasps/seed_0 + branch and bound 60 (top 3)", family: "grasp clones (runs/clone_agent_grasps)", search: "branch and bound 60, top 3"}
  - {policy: grasp clone 1, timing: clones, label: "runs/clone_agent_grasps/seed_1", family: "grasp clones (runs/clone_agent_grasps)", search: "alone"}
  - {policy: grasp clone 1 + lookahead 20, timing: clones, label: "runs/clone_agent_grasps/seed_1 + lookahead 20", family: "grasp clones (runs/clone_agent_grasps)", search: "lookahead 20"}
  - {policy: grasp clone 1 + lookahead 200 top 5, timing: clones, label: "runs/clone_agent_grasps/seed_1 + lookahead 200 (top 5)", family: "grasp clones (runs/clone_agent_grasps)", search: "lookahead, beam (top 5 in 200, top 3 in 60)"}
  - {policy: grasp clone 1 + branch and bound 60 top 3, timing: clones, label: "runs/clone_agent_grasps/seed_1 + branch and bound 60 (top 3)", family: "grasp clones (runs/clone_agent_grasps)", search: "branch and bound 60, top 3"}
  - {policy: grasp clone 2, timing: clones, label: "runs/clone_agent_grasps/seed_2", family: "grasp clones (runs/clone_agent_grasps)", search: "alone"}
  - {policy: grasp clone 2 + lookahead 20, timing: clones, label: "runs/clone_agent_grasps/seed_2 + lookahead 20", family: "grasp clones (runs/clone_agent_grasps)", search: "lookahead 20"}
  - {policy: grasp clone 2 + lookahead 200 top 5, timing: clones, label: "runs/clone_agent_grasps/seed_2 + lookahead 200 (top 5)", family: "grasp clones (runs/clone_agent_grasps)", search: "lookahead, beam (top 5 in 200, top 3 in 60)"}
  - {policy: grasp clone 2 + branch and bound 60 top 3, timing: clones, label: "runs/clone_agent_grasps/seed_2 + branch and bound 60 (top 3)", family: "grasp clones (runs/clone_agent_grasps)", search: "branch and bound 60, top 3"}
  - {policy: model ensemble, timing: ensemble, label: "ensemble (runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2)", family: "model ensemble (its three model clones)", search: "alone"}
  - {policy: model ensemble + lookahead 60 top 3, timing: ensemble, label: "ensemble (runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2) + lookahead 60 (top 3)", family: "model ensemble (its three model clones)", search: "lookahead, beam (top 5 in 200, top 3 in 60)"}
  - {policy: model ensemble + branch and bound 60 top 3 improving 10, timing: ensemble, label: "ensemble (runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2) + branch and bound 60 (top 3, improving 10)", family: "model ensemble (its three model clones)", search: "branch and bound 60, top 3, improving 10"}
  - {policy: model ensemble + branch and bound 60 top 3, timing: ensemble, label: "ensemble (runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2) + branch and bound 60 (top 3)", family: "model ensemble (its three model clones)", search: "branch and bound 60, top 3"}
