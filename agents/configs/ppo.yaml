# PPO on the Box(17) encoding: 16 mode scores (argmax over the modes action_masks allows) and the
# switching fraction. Top-level keys are PPO arguments, except the run settings policy, vec_env,
# progress_bar, env_kwargs, normalize, eval, checkpoint (agents/config.py). Sections: `default`,
# then one per env id, merged in that order.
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
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 128
  n_epochs: 10
  gamma: 1.0          # episodes are <= 10 decisions and the objective is the undiscounted cost
  gae_lambda: 1.0
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -0.5

WholeArmGraspBox-v0: {}

WholeArmGraspRandomBox-v0:
  env_kwargs:
    task_pool: 64
