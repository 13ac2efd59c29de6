"""The project's model of a room: worlds as TOML (scenarios/), validated, with the geometry of clearance and ranging."""
