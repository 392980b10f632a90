//! The simulated robots' joint-level models: the Franka Panda ([`panda`]) and the scoop
//! gripper ([`gripper`]). They integrate commanded velocities under their limits and report
//! every clip; the scenes place the tool where they say it is.

pub mod gripper;
pub mod panda;
