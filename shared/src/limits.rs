//! The kernel's sizes and clocks: the constants every other module builds on, in a leaf module
//! that imports nothing, so the wire types, the tasks and the policy can all use them without an
//! import circle. `task` re-exports them, where most code reads them.

/// Standard gravity used by every task, m/s^2.
pub const GRAVITY: f64 = 9.81;

/// The largest morphology of any task (Catch has 5 parameters).
pub const MAX_MORPHOLOGY: usize = 5;
/// The largest observation of any task (Panda-UPush has 18 entries).
pub const MAX_OBSERVATION: usize = 32;
/// The largest action of any task (Scoop has 4).
pub const MAX_ACTION: usize = 4;
/// The period of the real-time control loop, ns (1 kHz, the Franka interface rate).
pub const CONTROL_PERIOD_NS: u64 = 1_000_000;
/// The physics step of the hardware-in-the-loop world, s: one per control cycle, so the robot
/// model integrates at the rate it is commanded.
pub const ARM_PHYSICS_DT: f64 = CONTROL_PERIOD_NS as f64 * 1e-9;
