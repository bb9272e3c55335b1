# A critic of the agents' decisions from the searches' branches (python -m experiments.segment_critic).
#
# env_id: the agents' encoded id (the critic rates its actions); max_evaluations: the branch and
# bound's budget per task (segments solved, every one a sample); wide_seeds: [start, stop) of
# the wide family's draws besides the tier's train split (outside 0..199, as the clones'
# demonstrations); tier_tasks / eval_tasks: null for every task of the train / held-out split,
# else the first n; critic_seeds, net_arch, epochs, batch_size, learning_rate: the critics'
# fits (agents.critic.fit_critic); threshold: the failure probability from which CriticFilter
# puts an action back; filters: CriticFilter's variants (within: only the agent's first n
# actions reordered, so that a beam of that width keeps the agent's set); agents: run directories (a list of them: an ensemble), evaluated without
# and with the first critic, alone and guiding each search of guided (GuidedPolicy's
# lookahead budget, top_k, first_found, improve).
env_id: WholeArmGraspDexterousDiscrete-v0
max_evaluations: 800
wide_seeds: [1000, 1400]
tier_tasks: null
eval_tasks: null
critic_seeds: [0]
net_arch: [256, 256]
epochs: 40
batch_size: 4096
learning_rate: 1.0e-3
threshold: 0.5
filters: [{}, {within: 3}]
agents:
  - runs/clone_agent/seed_0
  - runs/clone_agent/seed_1
  - runs/clone_agent/seed_2
  - [runs/clone_agent/seed_0, runs/clone_agent/seed_1, runs/clone_agent/seed_2]
guided:
  - {lookahead: 60, top_k: 3}
  - {lookahead: 60, top_k: 3, first_found: false, improve: 10}
  - {lookahead: 60, top_k: 3, first_found: false}

# --quick: a tiny run for the tests
quick: {max_evaluations: 40, wide_seeds: [1000, 1002], tier_tasks: 2, eval_tasks: 2, epochs: 2,
        agents: [agents/pretrained/WholeArmGraspDexterousDiscrete-v0], guided: [{lookahead: 3}]}
