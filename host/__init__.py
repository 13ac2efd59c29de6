"""kiwi host: protocol codec, serial link, kinematics, controllers, planner and the CLI."""
