//! The files of run folders, each with its name defined once, one type it is written from and
//! read back through, and one loader that names the file in every error.
//!
//! - [`optimize`]: a search's `state.json`, `history.csv`, `best.json`, and a GA shard's line;
//! - [`pipeline`]: a pipeline's stage folders, ablations, `summary.json` and `report.md`;
//! - [`sweep`]: a sweep's points and its CSV;
//! - [`table`]: a table's `table.json`, `table.md` and its searches' Q caches;
//! - [`train`]: a training run's `checkpoint.bin`, `metrics.csv` and `config.json`.

pub mod optimize;
pub mod pipeline;
pub mod sweep;
pub mod table;
pub mod train;
