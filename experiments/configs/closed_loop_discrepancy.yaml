# The agents' search order under model-plant mismatch: the cloned ensemble's branch and bound
# walked by limited discrepancy search against the same search depth first, and the closed-loop
# re-planner (python -m experiments.closed_loop --config
# experiments/configs/closed_loop_discrepancy.yaml --out results/closed_loop_discrepancy --ray
# --workers 2, issue 10).
#
# closed_loop_budget.yaml's executor, draws, re-planner, agents (runs/clone_agent of
# clone_agent.yaml), targets and figure. In closed_loop_budget the depth-first branch and bound
# over the ensemble's top 3 actions needs 120 to 240 segments to find task 26's cheap plan,
# which leaves the ensemble's first choice at several decisions (three short rolling segments
# before the long one), because depth first spends its budget under the agent's first action.
# Limited discrepancy search (baselines.search.decision_search, order: discrepancy) spends it
# on the plans that depart least from the agent's choices, wherever in the episode. Its budgets
# here run from 20 to 120 segments, and at 60 with the improvement after the first plan bounded
# to 10 segments (improve: 10; the discrepancy order spends them on the plans one departure
# from the first); the depth-first searches of 60 segments are run again on the same host, so
# that both orders' decision times are measured together.

base: closed_loop_budget.yaml

sections:
  mismatch:
    title: The agents' search order under model-plant mismatch (default task and the tier's held-out tasks)
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: model ensemble + branch and bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false}, env_kwargs: {feedback: open}}
      - {name: model ensemble + branch and bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 20 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 20, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 30 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 30, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 40 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 40, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 60 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 120 top 3, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 120, top_k: 3, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 60 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 5, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 60 top 3 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 3, first_found: false, improve: 10, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 60 top 5 improving 10, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 60, top_k: 5, first_found: false, improve: 10, order: discrepancy}, env_kwargs: {feedback: open}}
