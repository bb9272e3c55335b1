# DQN on the Discrete(80) encoding (16 modes x 5 switching-time bins). DQN does not use the
# action masks: a masked-out action is simply a failure (-72), which it learns to avoid.
# Top-level keys are DQN arguments, except the run settings policy, vec_env, progress_bar,
# env_kwargs, normalize, eval, checkpoint.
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
    save_replay_buffer: true
  # hyperparameters
  learning_rate: 5.0e-4
  buffer_size: 50000
  learning_starts: 1000
  batch_size: 64
  tau: 1.0
  gamma: 0.99
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 1000
  exploration_fraction: 0.3
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.05
  max_grad_norm: 10
  policy_kwargs:
    net_arch: [64, 64]

WholeArmGraspDiscrete-v0: {}

WholeArmGraspRandomDiscrete-v0:
  env_kwargs:
    task_pool: 64
