# SAC on the Box(17) encoding (see ppo.yaml). Top-level keys are SAC arguments, except the run
# settings policy, vec_env, progress_bar, env_kwargs, normalize, eval, checkpoint.
# One gradient step per vectorised step (2 env steps with n_envs=2) keeps the learner's share of
# a single CPU thread close to the environments'.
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
  learning_rate: 3.0e-4
  buffer_size: 50000
  learning_starts: 1000
  batch_size: 128
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [128, 128]

WholeArmGraspBox-v0: {}

WholeArmGraspRandomBox-v0:
  env_kwargs:
    task_pool: 64
