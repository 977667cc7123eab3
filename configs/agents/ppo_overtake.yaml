# PPO on the train split of TSCOvertake-v0 (python -m agents.train --config this -o runs/ppo).
# Meta-actions (lane changes, 5 target speeds) and the default Kinematics observation; 100k steps
# on 2 DummyVecEnv environments.
algo: ppo
env: TSCOvertake-v0
env_kwargs:
  config:
    library_size: 500   # the bundled overtaking's first 500 enumerated classes (~400 train)
total_timesteps: 100000
n_envs: 2
policy: MlpPolicy
hyperparams:
  learning_rate: 5.0e-4
  n_steps: 1024          # per env: 2048 steps per update, about 10 episodes
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.01
  clip_range: 0.2
policy_kwargs:
  net_arch: [64, 64]
checkpoint_every: 20000
seed: 0
