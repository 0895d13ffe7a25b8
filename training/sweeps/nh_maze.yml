# The README's NHUnicycle-v0 agent in the maze (training/pretrained/nh_maze), a curriculum:
# 250k steps in random worlds (pretrain, of a 2M-step schedule), then 750k in the maze (of 1M),
# started from the first run's weights; 3 training seeds. About 40 CPU-minutes a trial here.
name: nh_maze
env: NHUnicycle-v0
env_kwargs: {world: maze}
pretrain:
  env_kwargs: {world: random}
  timesteps: 2000000
  stop_at: 250000
  eval_freq: 50000
  train_args: [--checkpoint-freq, 50000]
train_args: [--checkpoint-freq, 25000]
timesteps: 1000000
stop_at: 750000
eval_freq: 25000
eval_episodes: 50
ratio_episodes: 20
final_episodes: 100
space:
  seed: [0, 1, 2]
