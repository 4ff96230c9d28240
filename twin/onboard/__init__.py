"""What runs on the robot's computer: mocap frames -> estimator -> policy -> servo targets."""
