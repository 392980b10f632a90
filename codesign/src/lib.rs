//! The offline co-designer of CageCoOpt.
//!
//! - [`env`](mod@env): the RL environments over firmware-sim's worlds;
//! - [`ppo`]: PPO with hand-written backward passes, the lower level;
//! - [`gp`]: the GP with the ICM kernel; [`bo`]: MTBO, BO, GA and random search, the upper level;
//! - [`mee`]: the reference Minimum Escape Energy (lattice and sampling escape-path search);
//! - [`eval`] and [`export`]: evaluation, and the int8 blob;
//! - [`plot`]: the report's figures (SVG and PNG);
//! - [`stats`]: mean and spread, quantiles, rank correlation;
//! - [`paper`]: the paper's published figures, shipped as data;
//! - [`cli`]: the `codesign` command line.

pub mod bo;
pub mod cli;
pub mod config;
pub mod env;
pub mod eval;
pub mod export;
pub mod gp;
pub mod io;
pub mod mee;
pub mod paper;
pub mod plot;
pub mod ppo;
pub mod stats;
