"""What the robot and the service both import: geometry, roadmaps and their wire format, the controllers' contract."""
