"""The robot/cloud split: roadmaps precomputed by a service, path queries answered on the robot (docs/cloud.md)."""
