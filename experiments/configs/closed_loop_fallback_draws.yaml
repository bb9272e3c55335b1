# closed_loop_fallback.yaml's policies on three fresh plant draws per task (python -m
# experiments.closed_loop --config experiments/configs/closed_loop_fallback_draws.yaml --out
# results/closed_loop_fallback_draws --ray --workers 2, issue 10).
#
# closed_loop_fallback's options (the fallback of 20 segments, the zero-decision incumbent, the
# improve values) were chosen on the held-out tasks under mismatch seeds 0, 1 and 2. These are
# the same tasks, executor, re-planner and agents under seeds 3, 4 and 5 (task N's seeds
# shifted by 1000 (N + 1), as there): plant draws no choice has seen. The agents plan in the
# model, which never sees the draw, so their plans are those of closed_loop_fallback; what the
# draws change is how the plans execute and what the re-planner measures, plans and executes,
# and so each row's success, cost ratio and decision-time ratio on a second sample.

base: closed_loop_budget.yaml

sections:
  mismatch:
    title: The agents' search with a zero-decision incumbent and a fallback over the other first modes, on fresh plant draws (mismatch seeds 3-5; default task and the tier's held-out tasks)
    env_seeds: [3, 4, 5]
    policies:
      - {name: fixed-4, kind: fixed, params: {n_segments: 4}, env_kwargs: {feedback: open}}
      - {name: receding-10-fallback, kind: receding, params: {it_max: 10, seed: 0}, env_kwargs: {feedback: fallback}}
      - {name: model ensemble + discrepancy bound 12 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 12, top_k: 5, first_found: false, order: discrepancy}, env_kwargs: {feedback: open}}
      - {name: model ensemble + discrepancy bound 12 top 5 fallback 20, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 12, top_k: 5, first_found: false, order: discrepancy, fallback: 20}, env_kwargs: {feedback: open}}
      - {name: model ensemble + zero-decision 4 + discrepancy bound 16 top 5, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 16, top_k: 5, first_found: false, order: discrepancy, zero_decision: 4}, env_kwargs: {feedback: open}}
      - {name: model ensemble + zero-decision 4 + discrepancy bound 16 top 5 fallback 20, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 16, top_k: 5, first_found: false, order: discrepancy, zero_decision: 4, fallback: 20}, env_kwargs: {feedback: open}}
      - {name: model ensemble + zero-decision 4 + discrepancy bound 16 top 5 improving 8 fallback 20, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 16, top_k: 5, first_found: false, order: discrepancy, zero_decision: 4, improve: 8, fallback: 20}, env_kwargs: {feedback: open}}
      - {name: model ensemble + zero-decision 4 + discrepancy bound 16 top 5 improving 6 fallback 20, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 16, top_k: 5, first_found: false, order: discrepancy, zero_decision: 4, improve: 6, fallback: 20}, env_kwargs: {feedback: open}}
      - {name: model ensemble + zero-decision 4 + discrepancy bound 20 top 5 fallback 20, kind: agent, params: {run: [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2], lookahead: 20, top_k: 5, first_found: false, order: discrepancy, zero_decision: 4, fallback: 20}, env_kwargs: {feedback: open}}
