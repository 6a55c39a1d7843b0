"""The path of a frame in Cartesian space, turned into a joint motion by inverse kinematics."""
