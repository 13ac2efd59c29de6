"""The cloud service: FastAPI app, map store, background roadmap precomputation, limits (docs/cloud.md)."""
