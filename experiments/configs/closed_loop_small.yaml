# A smaller run of experiments/configs/closed_loop.yaml, on a subset of the held-out tasks
# (python -m experiments.closed_loop --config experiments/configs/closed_loop_small.yaml):
# the default task and 5 of the 28 held-out tier tasks (the first 3 dexterous and the first 2
# rolling ones of the split), 3 mismatch draws each; everything else as in the base. The
# table's header projects the base's full run from the measured time per episode.

base: closed_loop.yaml
sections:
  mismatch:
    task_seeds: [1, 5, 15, 4, 8]
