//! `codesign report DIR`: plots (SVG and PNG) and one `report.html` for a `codesign pipeline`
//! folder (`codesign::workflow::report`).

use std::io::Write;
use std::path::PathBuf;

use crate::workflow::report::Report;

/// What `report` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct ReportArgs {
    /// A `codesign pipeline` folder (train/metrics.csv, mtbo/, sweep.csv, summary.json).
    pub dir: PathBuf,
    /// The paper's figures, drawn beside ours (default: the ones shipped with codesign,
    /// `codesign/data/paper_results.json`; a file of the same form replaces them).
    #[arg(long)]
    pub paper: Option<PathBuf>,
    /// A `codesign table` folder: its table.md goes into the page and its Q beside the paper's
    /// into a figure.
    #[arg(long)]
    pub table: Option<PathBuf>,
    /// Other `codesign train` folders whose training curves join the pipeline's (e.g. the same
    /// task w/o MEE, `--no-mee`, or w/o disturbance, `--sigma 0`), labelled from their
    /// config.json.
    #[arg(long, value_delimiter = ',')]
    pub compare: Vec<PathBuf>,
}

/// Runs `report` and prints where the page is.
pub fn run(a: ReportArgs, out: &mut impl Write) -> Result<PathBuf, String> {
    let page = crate::workflow::report::run(&Report {
        dir: a.dir,
        paper: a.paper,
        table: a.table,
        compare: a.compare,
    })?;
    let _ = writeln!(out, "{}", page.display());
    Ok(page)
}
