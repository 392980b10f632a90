//! The simulated robot of CageCoOpt, in rapier3d: the worlds of the four tasks built from
//! `(task, morphology, shape, seed, fidelity)`, stepped deterministically, read out as
//! [`shared::wire::RobotState`].
//!
//! The same scene code serves training (`codesign`, in-process, the fast `kinematic` fidelity)
//! and the hardware-in-the-loop tests (the `firmware-sim` binary over iceoryx2), so the gap
//! between the two is measured rather than hidden.
//!
//! Built so far: the planar worlds (Catch and VPush) at the kinematic fidelity. Panda-UPush and
//! Scoop, the arm fidelity, and the iceoryx2 server are still to come; asking for them is a
//! [`scene::SceneError::NotBuilt`] error, never a silent fallback.

pub mod arm;
pub mod rng;
pub mod scene;
pub mod serve;

pub use rng::SceneRng;
pub use scene::{Fidelity, Scene, SceneConfig, SceneError};
