# DQN on the train split of TSCOvertake-v0 (python -m agents.train --config this -o runs/dqn).
# Meta-actions and the default Kinematics observation; highway-env's DQN recipe (MLP 256x256,
# small buffer, frequent target updates) with a longer horizon (gamma 0.95, about 4 s at 5 Hz)
# because the overtaking's scenes take seconds to realise.
algo: dqn
env: TSCOvertake-v0
env_kwargs:
  config:
    library_size: 500   # the bundled overtaking's first 500 enumerated classes (~400 train)
    # Train on the scene rewards alone, unnormalised (both measured with PPO, 100k steps):
    # - normalised (the env's default, as highway-env), every step that gives nothing is worth
    #   0.5, so a crash costs the rest of the episode, about 50 times a scene's progress at
    #   gamma 0.95: PPO never crashed but never finished an overtaking (0 of 50 held-out);
    # - the speed term pays every step at once, the crash it leads to comes 100 steps later,
    #   beyond gamma 0.95's horizon: PPO learnt to press FASTER into the car (50 of 50 crashed).
    normalize_reward: false
    high_speed_reward: 0.0
total_timesteps: 100000
n_envs: 2
policy: MlpPolicy
hyperparams:
  learning_rate: 5.0e-4
  buffer_size: 15000
  learning_starts: 200
  batch_size: 32
  gamma: 0.95
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 50
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
policy_kwargs:
  net_arch: [256, 256]
checkpoint_every: 20000
seed: 0
