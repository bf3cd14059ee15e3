"""PPO training (stable-baselines3) and the evaluation that puts rules and learned policies side by side."""
