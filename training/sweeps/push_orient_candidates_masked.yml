# The README's masked PushOrient-v0 agent (training/pretrained/push_orient_candidates_masked):
# the shipped push_orient_candidates fine-tuned with MaskablePPO under the env's action masks
# (mask_revisits=True), 100k steps at a low learning rate; 3 training seeds from the same source.
# About 8 CPU-minutes a trial here (single envs: mask_revisits has no native vector env).
name: push_orient_candidates_masked
env: PushOrient-v0
env_kwargs: {part: random, action_type: discrete, n_angles: 36, obs_type: candidates, mask_revisits: true}
train_args: [--algo, ppo_mask, --variant, random_candidates_revisits,
             --init-from, training/pretrained/push_orient_candidates,
             --hyperparams, "learning_rate=lin_2e-4"]
timesteps: 100000
eval_freq: 10000
eval_episodes: 100
ratio_episodes: 50
final_episodes: 500
space:
  seed: [0, 1, 2]
