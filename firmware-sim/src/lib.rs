//! The simulated Franka Panda, U tool and scoop gripper in rapier3d, and the training worlds (issue: firmware-sim). Not built yet.
