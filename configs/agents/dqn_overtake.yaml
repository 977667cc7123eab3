# DQN on the train split of TSCOvertake-v0 (python -m agents.train --config this -o runs/dqn).
# Meta-actions and the default Kinematics observation, as highway-env's DQN examples.
algo: dqn
env: TSCOvertake-v0
env_kwargs:
  config:
    library_size: 500
total_timesteps: 100000
n_envs: 2
policy: MlpPolicy
hyperparams:
  learning_rate: 5.0e-4
  buffer_size: 50000
  learning_starts: 1000
  batch_size: 64
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 500
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
policy_kwargs:
  net_arch: [256, 256]
checkpoint_every: 20000
seed: 0
