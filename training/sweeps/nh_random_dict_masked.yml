# The README's masked NHUnicycle-v0 agent for random worlds (training/pretrained/nh_random_dict_masked
# from this recipe with seed 0): the shipped nh_random_dict fine-tuned with MaskablePPO under
# the env's action masks (mask_revisits and mask_collisions: NHP's pruning rules), 200k steps at
# a low learning rate; 3 training seeds from the same source. About 20 CPU-minutes a trial here.
name: nh_random_dict_masked
env: NHUnicycle-v0
env_kwargs: {world: random, obs_type: dict, mask_revisits: true, mask_collisions: true}
train_args: [--algo, ppo_mask, --variant, random_dict_pruned,
             --init-from, training/pretrained/nh_random_dict,
             --hyperparams, "learning_rate=lin_1e-4", --checkpoint-freq, 25000]
timesteps: 200000
eval_freq: 25000
eval_episodes: 50
ratio_episodes: 20
final_episodes: 100
space:
  seed: [0, 1, 2]
