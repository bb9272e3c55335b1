algo: maskable_ppo
env_id: WholeArmGraspDexterousMismatchDiscrete-v0
seed: 0
n_envs: 1
timesteps: 6000
num_timesteps: 36224
interrupted: false
resumed_from: agents/pretrained/WholeArmGraspDexterousDiscrete-v0/model.zip
resumed_from_num_timesteps: 30208
policy: MlpPolicy
vec_env: subproc
progress_bar: false
env_kwargs:
  physics: pybullet
normalize:
  enabled: false
eval:
  freq: 2000
  n_episodes: 12
  physics: pybullet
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
