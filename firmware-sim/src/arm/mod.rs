//! The simulated robots' joint-level models: the Franka Panda ([`panda`]) and the scoop
//! gripper ([`gripper`]). They integrate commanded velocities under their limits and report
//! every clip; the scenes place the tool where they say it is. Also the FR3 written out as a
//! MuJoCo model for an FCI simulator ([`mjcf`]).

pub mod gripper;
pub mod mjcf;
pub mod panda;
