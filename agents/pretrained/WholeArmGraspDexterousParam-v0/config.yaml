algo: hybrid_ppo
env_id: WholeArmGraspDexterousParam-v0
seed: 2
n_envs: 2
timesteps: 12000
num_timesteps: 12032
interrupted: false
resumed_from: null
resumed_from_num_timesteps: null
policy: MlpPolicy
vec_env: subproc
progress_bar: true
env_kwargs:
  physics: model
normalize:
  enabled: false
eval:
  freq: 2000
  n_episodes: 12
  physics: model
  deterministic: true
  task_seed_start: 10000
checkpoint:
  freq: 10000
learning_rate: 0.001
n_steps: 128
batch_size: 64
n_epochs: 5
gamma: 1.0
gae_lambda: 1.0
clip_range: 0.2
ent_coef: 0.01
vf_coef: 0.5
max_grad_norm: 0.5
policy_kwargs:
  net_arch:
  - 64
  - 64
  log_std_init: -1.0
