//! The offline co-designer of CageCoOpt.
//!
//! - [`env`](mod@env): the RL environments over firmware-sim's worlds;
//! - [`ppo`]: PPO with hand-written backward passes, the lower level;
//! - [`gp`]: the GP with the ICM kernel; [`bo`]: MTBO, BO, GA and random search, the upper level;
//! - [`runs`]: the files of run folders, typed; [`workflow`]: each stage as a library call over
//!   its run folder (train, optimize, ...), which the CLI and the pipeline call;
//! - [`mee`]: the reference Minimum Escape Energy (lattice and sampling escape-path search);
//! - [`eval`] and [`export`]: evaluation, and the int8 blob;
//! - [`plot`]: the report's figures (SVG and PNG);
//! - [`shard`]: runs split across a cluster's machines, and the checks that merge them;
//! - [`stats`]: mean and spread, quantiles, rank correlation;
//! - [`paper`]: the paper's published figures, shipped as data;
//! - [`error`]: the library's error, naming the file, field or setting at fault;
//! - [`config`]: a training run's settings; [`inputs`]: checks of values from outside;
//!   [`io`]: bounded reads and atomic writes; [`progress`]: progress bars;
//! - [`cli`]: the `codesign` command line, a thin face of [`workflow`]: each subcommand parses
//!   its arguments, calls the library and prints.

pub mod bo;
pub mod cli;
pub mod config;
pub mod env;
pub mod error;
pub mod eval;
pub mod export;
pub mod gp;
pub mod inputs;
pub mod io;
pub mod mee;
pub mod paper;
pub mod plot;
pub mod ppo;
pub mod progress;
pub mod runs;
pub mod shard;
pub mod stats;
pub mod workflow;
