# HybridPPO (agents.hybrid) on a hybrid action: the parameterized encoding
# (Tuple(Discrete(16), Tuple(Box x 16))) or the native Tuple(Discrete(16), Box), with the
# environment's action_masks: a masked categorical over the 16 modes and a Gaussian per mode for
# its switching fraction (and null_motion with redundancy=True). Top-level keys are HybridPPO
# (= MaskablePPO) arguments, except the run settings policy, vec_env, progress_bar, env_kwargs,
# normalize, eval, checkpoint (agents/config.py). Sections: `default`, then one per env id,
# merged in that order.
default:
  policy: MlpPolicy
  vec_env: subproc
  progress_bar: true
  env_kwargs:
    physics: model
  normalize:
    enabled: false
  eval:
    freq: 2000
    n_episodes: 10
    physics: model
    deterministic: true
    task_seed_start: 10000
  checkpoint:
    freq: 10000
  # The PPO settings are MaskablePPO's on the Discrete id (agents/configs/maskable_ppo.yaml: why
  # no discount, Monte-Carlo returns and no entropy bonus on the default task), so the two differ
  # by the action head alone. log_std_init -1 (std 0.37 in the [-1, 1] units of the parameters,
  # 0.18 of a switching fraction) is the toy's (agents.hybrid.toy.TOY_HYPER): -0.5 learned the
  # toy's per-mode parameters more slowly (results/hybrid_toy/table.md).
  learning_rate: 1.0e-3
  n_steps: 128        # per env: 256 steps per update with n_envs=2
  batch_size: 64
  n_epochs: 5
  gamma: 1.0
  gae_lambda: 1.0
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0

WholeArmGraspParam-v0: {}

WholeArmGrasp-v0: {}

WholeArmGraspRandom-v0:
  env_kwargs:
    task_pool: 64

# The dexterous tier (16 modes, a switching fraction and a null_motion per mode): as for
# MaskablePPO on WholeArmGraspDexterousDiscrete-v0, a small entropy bonus to keep exploring past
# the all-rolling plan, and evaluation on 12 tasks of the tier's train split.
WholeArmGraspDexterousParam-v0:
  ent_coef: 0.01
  eval:
    n_episodes: 12

WholeArmGraspDexterous-v0:
  ent_coef: 0.01
  eval:
    n_episodes: 12
