# The agent's lookahead with a beam: how many of the agent's most probable actions to try per
# decision (GuidedPolicy top_k), chosen on the dexterous tier's train split in the model
# (python -m experiments.benchmark --config experiments/configs/lookahead_beam.yaml --out
# results/lookahead_beam).
#
# The clones of plans PyBullet executes (runs/clone_agent_rehearsed, made by python -m
# experiments.clone_agent --config experiments/configs/clone_agent_rehearsed.yaml) with 20 and 200
# segments of lookahead, trying every allowed action per decision (top_k null, the lookahead of
# results/dexterous_feedback) or only the agent's 2, 3 or 5 most probable. Model physics: what
# the lookahead finds is a plan in the model; PyBullet's execution is measured on the held-out
# split (experiments/configs/dexterous_feedback.yaml). The rule: for each budget, the smallest
# top_k with the most train successes over the three clones. The clones were taught 24 of these
# 30 tasks, so the figures here are above what the held-out split gives.

env: WholeArmGraspDexterous-v0
physics: model
env_kwargs: {}

task_seeds: train

policies:
  - {name: clone 0 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 20}}
  - {name: clone 1 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 20}}
  - {name: clone 2 + lookahead 20, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 20}}
  - {name: clone 0 + lookahead 20 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 20, top_k: 2}}
  - {name: clone 1 + lookahead 20 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 20, top_k: 2}}
  - {name: clone 2 + lookahead 20 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 20, top_k: 2}}
  - {name: clone 0 + lookahead 20 top 3, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 20, top_k: 3}}
  - {name: clone 1 + lookahead 20 top 3, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 20, top_k: 3}}
  - {name: clone 2 + lookahead 20 top 3, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 20, top_k: 3}}
  - {name: clone 0 + lookahead 20 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 20, top_k: 5}}
  - {name: clone 1 + lookahead 20 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 20, top_k: 5}}
  - {name: clone 2 + lookahead 20 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 20, top_k: 5}}
  - {name: clone 0 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200}}
  - {name: clone 1 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200}}
  - {name: clone 2 + lookahead 200, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200}}
  - {name: clone 0 + lookahead 200 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200, top_k: 2}}
  - {name: clone 1 + lookahead 200 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200, top_k: 2}}
  - {name: clone 2 + lookahead 200 top 2, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200, top_k: 2}}
  - {name: clone 0 + lookahead 200 top 3, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200, top_k: 3}}
  - {name: clone 1 + lookahead 200 top 3, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200, top_k: 3}}
  - {name: clone 2 + lookahead 200 top 3, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200, top_k: 3}}
  - {name: clone 0 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_0, lookahead: 200, top_k: 5}}
  - {name: clone 1 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_1, lookahead: 200, top_k: 5}}
  - {name: clone 2 + lookahead 200 top 5, kind: agent, params: {run: runs/clone_agent_rehearsed/seed_2, lookahead: 200, top_k: 5}}

reference: clone 0 + lookahead 200

max_seeds: null
kind_params: {}

quick:
  task_seeds: [0]
