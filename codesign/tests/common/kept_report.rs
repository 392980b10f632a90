//! Where the pipeline test (`cli_pipeline.rs`) keeps the report of its run, the page and its
//! figures, for the browser test (`report_browser.rs`) to load.

pub const KEPT_REPORT: &str = concat!(env!("CARGO_TARGET_TMPDIR"), "/pipeline-report");
