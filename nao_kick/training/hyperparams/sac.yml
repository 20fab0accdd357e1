# SAC for the residual on the WBOSC (rl-baselines3-zoo format; see ppo.yml). ResidualStart zeroes the actor's
# mean and sets its log std to -2; during learning_starts (10 000 steps) SB3 explores with uniformly random
# residuals (up to the env's scale_rad, 0.05 rad) before the first update.
NaoKickResidual-v1:
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 10000
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256])"
  callback: nao_kick.training.callbacks.ResidualStart
  env_kwargs:
    residual: {base: cmm, scale_rad: 0.05, history: 3}
    residual_penalty: 0.5
    noise: nominal
    ball_obs: vision_model
