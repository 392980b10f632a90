//! The simulated robot of CageCoOpt, in rapier3d: the worlds of the four tasks built from
//! `(task, morphology, shape, seed, fidelity)`, stepped deterministically, read out as
//! [`shared::wire::RobotState`].
//!
//! The same scene code serves training (`codesign`, in-process, the fast `kinematic` fidelity)
//! and the hardware-in-the-loop tests (the `firmware-sim` binary over iceoryx2), so the gap
//! between the two is measured rather than hidden.
//!
//! - [`scene`]: the worlds, at two fidelities: `kinematic` (the tool as a velocity-driven body,
//!   the task's training physics step) and `arm` (the tool on the simulated robot under its
//!   limits, physics every 1 ms control cycle);
//! - [`arm`]: the simulated Franka Panda (integrated from `shared::arm`'s kinematics and servo)
//!   and the scoop gripper's joints;
//! - [`serve`]: the robot over iceoryx2, lock-step or free-run, with the communication reflex and
//!   fault injection;
//! - [`perceive`]: a scene's object and goal published as perception, for a robot that reports only
//!   its joints (FCI);
//! - [`files`]: atomic file writes, for every binary of the workspace;
//! - everything random comes from `shared::rng`.
//!
//! Nothing here runs in parallel: a scene is one thread's work, and parallel training runs one
//! scene per environment, so results cannot depend on a thread count.

pub mod arm;
pub mod files;
pub mod perceive;
pub mod scene;
pub mod serve;

pub use scene::{Fidelity, Scene, SceneConfig, SceneError};
