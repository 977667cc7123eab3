# PPO on the train split of TSCOvertake-v0 (python -m agents.train --config this -o runs/ppo).
# Meta-actions (lane changes, 5 target speeds) and the default Kinematics observation; 100k steps
# on 2 DummyVecEnv environments, an update every 512 steps (about 2.5 episodes) so that 100k
# steps give about 200 updates, and a horizon of about 4 s (gamma 0.95) because each scene takes
# seconds to realise.
algo: ppo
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
  learning_rate: 3.0e-4
  n_steps: 256           # per env: 512 steps per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.01
  clip_range: 0.2
policy_kwargs:
  net_arch: [64, 64]
checkpoint_every: 20000
seed: 0
