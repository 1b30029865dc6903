"""Motion planning: tasks, trajectories, baselines and the optimal control problems."""
