"""Speed benchmarks; each prints its figures (nothing here is a timed test).

* ``python -m experiments.speed.inverse`` - the inverse problem (compiled kernel vs reference);
* ``python -m experiments.speed.env`` - environment episodes per second (model and PyBullet),
  ``action_masks`` timing, PyBullet overhead against raw stepping;
* ``python -m experiments.speed.planner`` - the paper's planner at it_max = 2 and 10;
* ``python -m experiments.speed.decisions`` - decision time per task on the dexterous tier,
  the planner at it_max = 10 against the agents alone and with a lookahead;
* ``python -m experiments.speed.ranking`` - an ensemble's action ranking: its stacked numpy
  pass against its members' torch passes, per call and in a guided search;
* ``python -m experiments.speed.tradeoff`` - those decision times joined with a benchmark's
  success and cost: issue 14's agent targets in one figure (``results/decision_time``).
"""
