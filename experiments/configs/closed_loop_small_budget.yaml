# The low end of the agents' search budget under model-plant mismatch: the cloned ensemble's
# branch and bound walked by limited discrepancy search at 8 to 20 segments, against the
# closed-loop re-planner (python -m experiments.closed_loop --config
# experiments/configs/closed_loop_small_budget.yaml --out results/closed_loop_small_budget --ray
# --workers 2, issue 10).
#
# closed_loop_budget.yaml's executor, draws, re-planner, agents (runs/clone_agent of
# clone_agent.yaml), targets and figure. In closed_loop_discrepancy the discrepancy order at 20
# segments over the ensemble's top 3 actions is within 5 % of the re-planner's cost (1.044) but
# 76 times faster, short of the 100 times of the target; at 60 segments it is within 1 % but
# 28 times faster. A hundredth of the re-planner's decision time is about 15 of the agent's
# segments. This study runs the budgets below 20 (8, 12, 16, and 20 again, on the same host as
# the re-planner), over the top 3 and the top 5 actions: where the cost ratio starts to rise as
# the budget falls.

base: closed_loop_budget.yaml

sections:
  mismatch:
    title: The agents' small search budgets under model-plant mismatch (default task and the tier's held-out tasks)
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: model ensemble + discrepancy bound 8 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 8, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 12 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 12, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 16 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 16, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 20 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 20, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 12 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 12, top_k: 5, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 16 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 16, top_k: 5, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
