# The README's NHUnicycle-v0 agent in random worlds (training/pretrained/nh_random: the 950k-step
# checkpoint of a 2M-step schedule), 3 training seeds. About 55 CPU-minutes a trial here.
name: nh_random
env: NHUnicycle-v0
env_kwargs: {world: random}
train_args: [--checkpoint-freq, 50000]
timesteps: 2000000
stop_at: 950000
eval_freq: 50000
eval_episodes: 50
ratio_episodes: 20
final_episodes: 100
space:
  seed: [0, 1, 2]
