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

/// What `sweep-figure` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct SweepFigureArgs {
    /// The task whose paper curves go beside.
    #[arg(long, value_parser = str::parse::<shared::task::TaskId>)]
    pub task: shared::task::TaskId,
    /// A curve: `RUN=CSV`, the `codesign train` folder the policy came from (its label and
    /// colour) and the `codesign sweep --csv` file of that policy. Repeat for more curves.
    #[arg(long = "sweep", required = true, value_parser = parse_sweep)]
    pub sweeps: Vec<(PathBuf, PathBuf)>,
    /// One curve per training condition (w/ and w/o MEE, trained w/ and w/o disturbance): the
    /// sweeps of its runs pooled, each point all their successes over all their episodes.
    #[arg(long)]
    pub pool: bool,
    /// The paper's figures (default: the ones shipped with codesign).
    #[arg(long)]
    pub paper: Option<PathBuf>,
    /// Write `<out>.svg` (and `<out>.png` with a font).
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_sweep(s: &str) -> Result<(PathBuf, PathBuf), String> {
    match s.split_once('=') {
        Some((run, csv)) if !run.is_empty() && !csv.is_empty() => {
            Ok((PathBuf::from(run), PathBuf::from(csv)))
        }
        _ => Err(format!(
            "'{s}' is not RUN=CSV (a train folder, '=', a sweep CSV)"
        )),
    }
}

/// Runs `sweep-figure`, prints its curves as a table (one row per curve, one column per sigma)
/// and where the figure is.
pub fn sweep_figure(a: SweepFigureArgs, out: &mut impl Write) -> Result<(), String> {
    let curves = crate::workflow::report::sweep_figure(
        a.task,
        &a.sweeps,
        a.pool,
        a.paper.as_deref(),
        &a.out,
    )?;
    let _ = write!(out, "{}", curves_table(&curves));
    let _ = writeln!(
        out,
        "wrote {}.svg and {}.csv",
        a.out.display(),
        a.out.display()
    );
    Ok(())
}

/// The curves as a text table: the sigmas of all curves as columns, "-" where a curve has no
/// point.
fn curves_table(curves: &[crate::plot::Series]) -> String {
    let mut sigmas: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .collect();
    sigmas.sort_by(f64::total_cmp);
    sigmas.dedup();
    let width = curves
        .iter()
        .map(|c| c.label.len())
        .max()
        .unwrap_or(0)
        .max(5);
    let mut t = format!("{:<width$}", "sigma");
    for s in &sigmas {
        t.push_str(&format!(" {s:>6}"));
    }
    t.push('\n');
    for c in curves {
        t.push_str(&format!("{:<width$}", c.label));
        for s in &sigmas {
            match c.points.iter().find(|p| p.0 == *s) {
                Some(p) => t.push_str(&format!(" {:>6.3}", p.1)),
                None => t.push_str(&format!(" {:>6}", "-")),
            }
        }
        t.push('\n');
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::Series;
    use plotters::style::RGBColor;

    #[test]
    fn the_curves_table_has_a_column_per_sigma_and_a_dash_where_a_curve_has_none() {
        let curve = |label: &str, points: Vec<(f64, f64)>| Series {
            label: label.into(),
            points,
            color: RGBColor(0, 0, 0),
            line: true,
            markers: false,
        };
        let t = curves_table(&[
            curve("ours", vec![(0.0, 0.9), (0.5, 0.25)]),
            curve("paper: w/ MEE", vec![(0.0, 0.84), (0.2, 0.8), (0.5, 0.816)]),
        ]);
        let rows: Vec<&str> = t.lines().collect();
        assert_eq!(rows.len(), 3);
        fn cells(r: &str) -> Vec<&str> {
            r.split_whitespace().rev().take(3).collect()
        }
        assert_eq!(cells(rows[0]), ["0.5", "0.2", "0"]);
        assert_eq!(cells(rows[1]), ["0.250", "-", "0.900"]);
        assert_eq!(cells(rows[2]), ["0.816", "0.800", "0.840"]);
    }
}
