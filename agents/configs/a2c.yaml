# A2C on the Box(17) encoding (see ppo.yaml). Top-level keys are A2C arguments, except the run
# settings policy, vec_env, progress_bar, env_kwargs, normalize, eval, checkpoint.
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
  # hyperparameters
  learning_rate: 7.0e-4
  n_steps: 16
  gamma: 1.0
  gae_lambda: 1.0
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true   # failures (-72) vs successes (about -1): keep the step size sane
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -0.5

WholeArmGraspBox-v0: {}

WholeArmGraspRandomBox-v0:
  env_kwargs:
    task_pool: 64
