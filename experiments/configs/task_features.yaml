# Clones that also observe the task's parameters (python -m experiments.task_features).
#
# clone_config: the clone study whose demonstrations are taught (its wide draws, budget, clone
# seeds, epochs and network; experiments/configs/clone_agent.yaml: the model clones of
# runs/clone_agent); demonstrations: the store its units are read from where present (the clone
# study's own, so a checkout that ran it computes nothing again; null: OUT/demonstrations.jsonl);
# variants: the task parameters each family of clones observes besides the env's observation
# (experiments.task_features.TASK_FEATURES; [] is the clone study's own clones, fitted again
# here by the same code); lookahead: the search each agent also guides on the held-out split
# (baselines.policies.GuidedPolicy: max_evaluations and top_k, the first plan found), the
# beam the README's tables use.
clone_config: experiments/configs/clone_agent.yaml
demonstrations: results/dexterous_clone/units.jsonl
variants:
  none: []
  friction: [mu]
  all: [mu, semi_axis_a, semi_axis_b, object_mass, link_radius]
lookahead: {budget: 60, top_k: 3}

# --quick: a tiny run for the tests (the clone config's own quick overlay applies too)
quick: {demonstrations: null, lookahead: {budget: 3, top_k: 2}}
