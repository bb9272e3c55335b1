# closed_loop_fallback.yaml's policies on three more fresh plant draws per task (python -m
# experiments.closed_loop --config experiments/configs/closed_loop_fallback_draws2.yaml --out
# results/closed_loop_fallback_draws2 --ray --workers 2, issue 10).
#
# closed_loop_fallback_draws.yaml (seeds 3-5) again on seeds 6, 7 and 8: on seeds 0-2 no row
# met the whole agent target, on seeds 3-5 two did, each within a fraction of a percent of the
# cost bound, so a third sample of three draws narrows the pooled estimate
# (closed_loop_fallback_pooled.yaml takes all nine). Decided before this run: it is the last
# sample of the study, and the pooled table stands whatever it shows.

base: closed_loop_budget.yaml

sections:
  mismatch:
    title: The agents' search with a zero-decision incumbent and a fallback over the other first modes, on fresh plant draws (mismatch seeds 6-8; default task and the tier's held-out tasks)
    env_seeds: [6, 7, 8]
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
