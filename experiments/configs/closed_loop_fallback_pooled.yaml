# closed_loop_fallback.yaml's, closed_loop_fallback_draws.yaml's and
# closed_loop_fallback_draws2.yaml's episodes as one table: the same policies over nine plant
# draws per task (mismatch seeds 0-8), 252 held-out episodes per policy (issue 10). It runs no
# episode of its own: its units are those three runs' stored ones (the units_mismatch.jsonl
# each writes into its --out directory; like every store, not committed), so after their three
# commands:
#
#   mkdir -p results/closed_loop_fallback_pooled
#   cat results/closed_loop_fallback/units_mismatch.jsonl \
#       results/closed_loop_fallback_draws/units_mismatch.jsonl \
#       results/closed_loop_fallback_draws2/units_mismatch.jsonl \
#       > results/closed_loop_fallback_pooled/units_mismatch.jsonl
#   python -m experiments.closed_loop --config experiments/configs/closed_loop_fallback_pooled.yaml \
#       --out results/closed_loop_fallback_pooled --resume
#
# (every unit's key and fingerprint match a stored outcome, so each is read back, not run; run
# without --resume it plays all 2349 episodes afresh, about 40 minutes on 2 workers). Each
# decision-time ratio then averages the three runs' machine states.

base: closed_loop_budget.yaml

sections:
  mismatch:
    title: The agents' search with a zero-decision incumbent and a fallback over the other first modes, over nine plant draws per task (mismatch seeds 0-8; default task and the tier's held-out tasks)
    env_seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8]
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
