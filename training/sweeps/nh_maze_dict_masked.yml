# The README's masked NHUnicycle-v0 maze agent (training/pretrained/nh_maze_dict_masked): the
# shipped nh_maze_dict fine-tuned with MaskablePPO under the env's action masks
# (mask_revisits=True), 100k steps at a low learning rate; 3 training seeds from the same
# source. About 6 CPU-minutes a trial here.
name: nh_maze_dict_masked
env: NHUnicycle-v0
env_kwargs: {world: maze, obs_type: dict, mask_revisits: true}
train_args: [--algo, ppo_mask, --variant, maze_dict, --init-from, training/pretrained/nh_maze_dict,
             --hyperparams, "learning_rate=lin_1e-4", --checkpoint-freq, 25000]
timesteps: 100000
eval_freq: 25000
eval_episodes: 50
ratio_episodes: 20
final_episodes: 100
space:
  seed: [0, 1, 2]
