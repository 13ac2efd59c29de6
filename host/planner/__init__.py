"""Trajectories and obstacle avoidance: the references the controllers follow."""
