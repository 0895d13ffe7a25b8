# The README's PushOrient-v0 agent on the fixed pentagon (training/pretrained/push_orient_pentagon),
# 3 training seeds: python -m training.sweep --config training/sweeps/push_orient_pentagon.yml --out runs/sweep_pentagon
# About 8 CPU-minutes a trial on this project's 2-core machine.
name: push_orient_pentagon
env: PushOrient-v0
env_kwargs: {part: pentagon, action_type: discrete, n_angles: 24}
timesteps: 100000
ratio_episodes: 20
final_episodes: 100
space:
  seed: [0, 1, 2]
