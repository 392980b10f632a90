//! The offline co-designer of CageCoOpt.
//!
//! - [`ppo`]: PPO with hand-written backward passes;
//! - [`cli`]: the `codesign` command line.

pub mod cli;
pub mod config;
pub mod env;
pub mod eval;
pub mod export;
pub mod gp;
pub mod io;
pub mod ppo;
