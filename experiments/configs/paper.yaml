# The reproduction of the paper's section 5 on the default task (python -m experiments.paper).
#
# step: grid [s] of the scan of the paper's sequence R1R2 -> R1R2 -> S1R2 -> R1R2;
# it_max / seeds: the randomized planner's comparison runs; graph_it_max / graph_seed: the run
# drawn as the transition graph (fig. 10, the paper's it_max = 2); exhaustive_grid: the grid of
# the exhaustive reference [s].
step: 0.1
it_max: 10
seeds: [0, 1, 2, 3, 4]
graph_it_max: 2
graph_seed: 3
exhaustive_grid: 0.25

# --quick: a tiny run for the tests (deep-merged over the above)
quick: {step: 0.5, it_max: 1, seeds: [0], graph_it_max: 1, graph_seed: 3, exhaustive_grid: 0.5}
