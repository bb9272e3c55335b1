# MaskablePPO (sb3-contrib) on the Discrete(80) encoding: 16 modes x 5 switching-time bins,
# with the environment's action_masks. Top-level keys are MaskablePPO arguments, except the run
# settings policy, vec_env, progress_bar, env_kwargs, normalize, eval, checkpoint
# (agents/config.py). Sections: `default`, then one per env id, merged in that order.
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
  # hyperparameters, tuned on the default task (physics="model", n_envs=2, seeds 0 and 1):
  # both reach the all-rolling [u=.25, u=.25, u=1] plan (99.35 raw) by 8-10k steps, against
  # 12-18k with lr 3e-4 / n_steps 256 / 10 epochs; 10 epochs with these small batches once
  # collapsed to 6 % training success for ~2k steps, 5 epochs did not. An entropy bonus only
  # slows this down: a multi-segment plan must fail less than 0.06 / 72 = 0.1 % of the time to
  # beat the single rolling segment (105.8 raw), so exploration noise itself is costly here.
  learning_rate: 1.0e-3
  n_steps: 128        # per env: 256 steps per update with n_envs=2
  batch_size: 64
  n_epochs: 5
  gamma: 1.0          # episodes are <= 10 decisions and the objective is the undiscounted cost
  gae_lambda: 1.0     # Monte-Carlo returns: short episodes, no value bias
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]

WholeArmGraspDiscrete-v0: {}

WholeArmGraspRandomDiscrete-v0:
  env_kwargs:
    task_pool: 64

# The dexterous tier (Discrete(240): 16 modes x 5 time bins x null levels -1/0/1): the tasks need
# sliding and whole-arm modes, so the policy must keep exploring past the safe all-rolling plan
# (which fails on most of them): a small entropy bonus, and evaluation on the tier's train split
# (agents.envs.eval_task_seeds; the held-out split is the benchmark's).
WholeArmGraspDexterousDiscrete-v0:
  ent_coef: 0.01
  eval:
    n_episodes: 12

# The dexterous tier under model-plant mismatch, closed loop: the tier's settings (a mismatch id
# trains and evaluates in PyBullet, where the plant draw lives: agents.config.MISMATCH_LAYER).
WholeArmGraspDexterousMismatchDiscrete-v0:
  ent_coef: 0.01
  eval:
    n_episodes: 12
