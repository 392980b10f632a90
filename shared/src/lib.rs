//! The no_std, no-alloc kernel of CageCoOpt.
//!
//! Everything that the offline co-designer (`codesign`), the simulated robot (`firmware-sim`) and
//! the 1 kHz runtime (`runtime`) must agree on lives here exactly once, so that what `codesign`
//! evaluated is, bit for bit, what `runtime` runs:
//!
//! - [`arm`]: the Franka arm's kinematics and Cartesian velocity servo (simulator and FCI runtime).
//! - [`limits`]: the sizes and clocks everything builds on (a leaf: it imports nothing).
//! - [`task`]: the four tasks of the paper (Catch, VPush, Panda-UPush, Scoop): morphology schemas,
//!   shape sets, observation and action layouts, limits, disturbance and timing defaults.
//! - [`wire`]: the fixed-size `#[repr(C)]` messages exchanged with the robot.
//! - [`blob`]: the checksummed policy blob that `codesign export` writes and `runtime` loads.
//! - [`policy`]: integer-only int8 MLP inference into caller-owned buffers.
//! - [`mee`]: the fast, closed-form Minimum Escape Energy of each task, in joules.
//! - [`planar`]: points, segments and objects' outlines in a plane, for the MEE on both sides.
//! - `ports` (feature `ipc`): both ends of the iceoryx2 protocol, with one typed error.
//! - [`rng`]: the seeded generator and seed derivation everything random is drawn from.
//!
//! Invariants: nothing here allocates, nothing here panics on input from outside (every decoder
//! returns an error value), and the same inputs give the same output bits on every platform
//! (integer arithmetic where it matters, `libm` instead of the host's C library elsewhere).
#![no_std]
#![deny(unsafe_code)]
#![warn(missing_docs)]

#[cfg(test)]
extern crate std;

pub mod arm;
pub mod blob;
pub mod control;
pub mod limits;
pub mod mee;
pub mod planar;
pub mod policy;
#[cfg(feature = "ipc")]
pub mod ports;
pub mod rng;
pub mod task;
pub mod wire;

#[cfg(test)]
mod testkit;
