algo: a2c
env_id: WholeArmGraspBox-v0
seed: 0
n_envs: 2
timesteps: 12000
num_timesteps: 12000
resumed_from: null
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
learning_rate: 0.0007
n_steps: 16
gamma: 1.0
gae_lambda: 1.0
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
normalize_advantage: true
policy_kwargs:
  net_arch:
  - 64
  - 64
  log_std_init: -0.5
