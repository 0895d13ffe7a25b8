# PPO hyperparameters in rl-zoo3's format (python -m rl_zoo3.train --algo ppo --env ENV_ID
# --gym-packages envs --conf-file training/hyperparams/ppo.yml).
# rl-zoo3 reads only the key equal to the env id; the main variants sit under keys
# "ENV_ID/VARIANT", which rl-zoo3 ignores and `python -m training.train` selects with
# --variant VARIANT or automatically when their env_kwargs all match the given --env-kwargs.

# PushOrient-v0 on a fixed part (the irregular pentagon, Goldberg plan of 5 pushes).
# Measured (runs/, 200k steps): with gamma 0.99, ent_coef 0.01 and raw rewards the
# deterministic policy still looped on one push at 110k steps (eval success 0); with
# gamma 0.95, no entropy bonus, reward normalisation and lr 1e-3 it solved the part in
# 5 pushes by 30k; at a constant lr the deterministic policy then flipped between 100% and
# 0% (a loop on one push) from one evaluation to the next, so the lr decays linearly to 0
# over 100k steps. Discrete directions: 24 of them (15 deg) realise the 5-push plan
# (the grid BFS finds 5) while a random agent succeeds 6% of the time (36: 1.7%).
PushOrient-v0:
  env_kwargs:
    part: pentagon
    action_type: discrete
    n_angles: 24
  n_envs: 8
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.0
  learning_rate: lin_1e-3
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64])"

# PushOrient-v0 on a new random polygon (3..10 vertices) each episode: one policy reads the
# part's radius function from the second half of the observation.
PushOrient-v0/random:
  env_kwargs:
    part: random
    action_type: discrete
    n_angles: 36
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.001
  learning_rate: lin_1e-3
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[256, 256])"

# FenceOrient-v0 on a fixed part (the irregular pentagon: the exact fence design has 5 fences,
# starting on the right), fence angles on a grid of 24 over [5, 85] deg (the grid optimum is
# also 5; a random agent succeeds 1.7% of the time). PushOrient-v0's fixed-part settings.
FenceOrient-v0:
  env_kwargs:
    part: pentagon
    action_type: discrete
    n_angles: 24
  n_envs: 8
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.0
  learning_rate: lin_1e-3
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64])"

# OneJointConveyor-v0 (the 1JOC) with the sensed pose, the square (its oracle's plans are 5
# motions from most starts to the default goal); continuous motions (mode and angle), the
# oracle's length not computed at reset (it costs a plan a reset). Not tuned: PushOrient-v0's
# fixed-part settings, longer (a motion's outcome depends on the pose in a continuous way).
OneJointConveyor-v0:
  env_kwargs:
    part: square
    sensing: pose
    action_type: continuous
    oracle_info: false
  n_envs: 8
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.0
  learning_rate: lin_1e-3
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[128, 128])"

# NHUnicycle-v0 in the maze (10 m x 10 m), random start and goal poses each episode.
# The reward is already shaped (progress on the obstacle-aware distance field); lidar and
# goal features lie in [-1, 1]. Normalising observations and rewards is rl-zoo3's usual
# choice for such navigation tasks.
NHUnicycle-v0:
  env_kwargs:
    world: maze
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.005
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[128, 128])"

# NHUnicycle-v0 with new random obstacles each episode.
NHUnicycle-v0/random:
  env_kwargs:
    world: random
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.005
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[128, 128])"

# PushOrient-v0, random parts, with CircularPushFeatures (training/features.py): the belief
# and the belief-weighted world-frame potential through circular convolutions, so the
# features rotate with the world as push directions do. --variant random-circular.
PushOrient-v0/random-circular:
  env_kwargs:
    part: random
    action_type: discrete
    n_angles: 36
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.001
  learning_rate: lin_1e-3
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class=CircularPushFeatures, net_arch=dict(pi=[64], vf=[64]))"

# NHUnicycle-v0 with obs_type="dict" (envs/navigation/observations.py): an egocentric 16x16 grid (0.25 m cells) of
# obstacle proximity and of the distance-to-goal field, lidar, goal, odometry, previous
# action and the field's descent direction, through NHDictFeatures (training/features.py: a
# small CNN on the grid). Every entry lies in [-1, 1], so only rewards are normalised.
# Measured (500 held-out episodes, most probable actions): maze 92.8% at 1.39x NHP after 200k
# random_dict + 250k maze_dict (--init-from); random worlds 77.6% at 1.53x after 600k. A goal
# given only as a fraction of the diagonal left agents circling 0.3 m from it: hence the
# goal's second, 1 m scale.
NHUnicycle-v0/random_dict:
  env_kwargs:
    world: random
    obs_type: dict
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MultiInputPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.003
  learning_rate: lin_5e-4
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class=NHDictFeatures, net_arch=[128, 128])"

NHUnicycle-v0/maze_dict:
  env_kwargs:
    world: maze
    obs_type: dict
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MultiInputPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.003
  learning_rate: lin_5e-4
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class=NHDictFeatures, net_arch=[128, 128])"

# PushOrient-v0, random parts, obs_type="candidates" (envs/orienting/candidate_observations.py): a row per grid
# direction, in the part frame, scored by one shared MLP (training/direction_policy.py), so
# the policy is exactly equivariant to rotations of the world by grid steps.
PushOrient-v0/random_candidates:
  env_kwargs:
    part: random
    action_type: discrete
    n_angles: 36
    obs_type: candidates
  n_envs: 8
  n_timesteps: !!float 5e5
  policy: 'training.direction_policy:CandidatePolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.001
  learning_rate: lin_1e-3
  clip_range: 0.2
  policy_kwargs: "dict(hidden=[64, 64])"
