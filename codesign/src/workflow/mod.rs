//! Each stage of the co-design as a library call over its run folder: what a `codesign`
//! subcommand does, minus parsing and printing. The command line (`crate::cli`) is a thin face
//! of these; `pipeline` chains them.
//!
//! - [`pipeline`]: all of them in order, resumable stage by stage;
//! - [`comparison`]: the paper budget's table and figures over policy seeds, shardable;
//! - [`report`]: the figures and `report.html` of a pipeline folder;
//! - [`sweep`]: the disturbance sweep;
//! - [`table`]: the paper's MTBO/BO/GA comparison over policy seeds;
//! - [`train`]: PPO for one universal policy, resumable bit for bit;
//! - [`evaluate`]: success and MEE of a policy or blob, all episodes or a shard;
//! - [`trace`]: one of an evaluation's episodes, action by action;
//! - [`export`]: the int8 blob, verified before it is written;
//! - [`optimize`]: the morphology search (MTBO, BO, GA, random), resumable and shardable.

pub mod comparison;
pub mod curves;
pub mod evaluate;
pub mod export;
pub mod optimize;
pub mod pipeline;
pub mod report;
pub mod sweep;
pub mod table;
pub mod trace;
pub mod train;
