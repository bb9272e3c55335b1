# Dataset aggregation for the tier's clones (python -m experiments.dagger).
#
# clone_config: the clone study whose demonstrations, expert (the encoding's bound and its
# max_evaluations), clone seeds, epochs and network are used (experiments/configs/clone_agent.yaml:
# the model clones of runs/clone_agent); demonstrations: the store its units are read from where
# present (the clone study's own; null: OUT/demonstrations.jsonl); rounds: rollouts of the
# learner and refits after round 0 (round 0: the clones of the demonstrations alone); lookahead:
# the search each agent also guides on the held-out split (baselines.policies.GuidedPolicy:
# max_evaluations and top_k, the first plan found), the beam the README's tables use.
clone_config: experiments/configs/clone_agent.yaml
demonstrations: results/dexterous_clone/units.jsonl
rounds: 2
lookahead: {budget: 60, top_k: 3}

# --quick: a tiny run for the tests (the clone config's own quick overlay applies too)
quick: {demonstrations: null, rounds: 1, lookahead: {budget: 3, top_k: 2}}
