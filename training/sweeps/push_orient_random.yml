# The README's PushOrient-v0 agent on random parts (training/pretrained/push_orient_random:
# CircularPushFeatures, the 500k-step checkpoint of a 2M-step schedule), 3 training seeds.
# About 35 CPU-minutes a trial on this project's 2-core machine.
name: push_orient_random
env: PushOrient-v0
env_kwargs: {part: random, action_type: discrete, n_angles: 36}
train_args: [--variant, random-circular, --checkpoint-freq, 50000]
timesteps: 2000000
stop_at: 500000
eval_freq: 50000
eval_episodes: 200
ratio_episodes: 50
final_episodes: 500
space:
  seed: [0, 1, 2]
