# PPO from scratch on NaoKick-v1 (no base controller): the residual's comparison, the same reward, conditions and
# PPO settings as ppo.yml (rl-baselines3-zoo format). Its policy explores more (log std -1): from scratch there is
# no working command to stay near.
NaoKick-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 1e-4
  clip_range: 0.1
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1, ortho_init=False, activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  env_kwargs:
    noise: nominal
    ball_obs: vision_model
