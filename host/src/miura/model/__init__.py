"""The Miura-ori model: design, kinematics, tendons, gripper geometry. No I/O, no transports."""
