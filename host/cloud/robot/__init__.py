"""The robot's side of the cloud: the roadmap client and its queries, the controller services' clients, the run."""
