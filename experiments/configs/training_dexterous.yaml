# The training profile of the dexterous tier alone (python -m experiments.benchmark --full
# --profile-config experiments/configs/training_dexterous.yaml ...; experiments/training_profile.py):
# the encoded agent (MaskablePPO on Discrete(240): 16 modes x 5 time bins x null levels -1/0/1)
# and the hybrid-action agent (HybridPPO on the parameterized Tuple(Discrete(16), Box(2) x 16):
# a masked mode and the chosen mode's switching fraction and null_motion), three seeds each, the
# same budget, trained and evaluated on the tier's train split (physics "model"). The learning
# curves draw the zero-decision plans (fixed, fixed-4), the planner (it_max 10) and the
# exhaustive grid on the same evaluation tasks as reference lines.

seeds: [0, 1, 2]
n_envs: 2

fixed: []

randomized:
  - {env_id: WholeArmGraspDexterousDiscrete-v0, algo: maskable_ppo, timesteps: 12000}
  - {env_id: WholeArmGraspDexterousParam-v0, algo: hybrid_ppo, timesteps: 12000}

timesteps: null
set: []
set_algo: {}

quick:
  seeds: [0]
  timesteps: 64
  set: [vec_env=dummy, progress_bar=false, eval.freq=32, eval.n_episodes=2, checkpoint.freq=0]
  set_algo:
    maskable_ppo: [n_steps=16, batch_size=16, n_epochs=1]
    hybrid_ppo: [n_steps=16, batch_size=16, n_epochs=1]
