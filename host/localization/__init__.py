"""Where the robot is: odometry corrected by sonar echoes off a known map."""
