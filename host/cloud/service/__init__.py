"""The cloud service: FastAPI app, maps, roadmap precompute, gain synthesis, adaptive updates, limits (docs/cloud.md)."""
