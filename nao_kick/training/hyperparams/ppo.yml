# PPO for the residual on the WBOSC, in rl-baselines3-zoo's format (keyed by env id). Both read it unchanged:
#   nao-kick train --config ppo
#   python -m rl_zoo3.train --algo ppo --env NaoKickResidual-v1 --gym-packages nao_kick.env \
#       --conf-file nao_kick/training/hyperparams/ppo.yml
# The residual starts at zero (ResidualStart zeroes the output layer: the untrained policy is the WBOSC), explores
# little (log std -2, as the zoo's MuJoCo configs) and its actor waits 5 rollouts while the critic learns the
# base's values; the env charges the residual's size (residual_penalty). Updates are kept small (learning rate 3e-5,
# 4096 steps per update, target_kl 0.02): with 1e-4, 2048 steps and no KL stop, seed 0 had approx_kl 0.07–0.18 and
# clip fractions 0.6–0.7 per update, and its training return fell from 7.9 to −7 within 450 k steps.
NaoKickResidual-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 2048
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-5
  clip_range: 0.1
  target_kl: 0.02
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2, ortho_init=False, activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  callback:
    - nao_kick.training.callbacks.ResidualStart:
        warmup_rollouts: 5
  env_kwargs:
    residual: {base: cmm, scale_rad: 0.05, history: 3}
    residual_penalty: 0.5
    noise: nominal
    ball_obs: vision_model
