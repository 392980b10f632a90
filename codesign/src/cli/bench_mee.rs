//! `codesign bench-mee`: the reference MEE solvers on the U-cage problem of the BIT*
//! comparison, error against time.

use std::io::Write;
use std::time::Instant;

use crate::mee::{
    GridConfig, SamplingConfig, Solution, UCAGE_ANALYTIC, solve_grid, solve_sampling,
    u_cage_benchmark,
};

/// What `bench-mee` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct BenchMeeArgs {
    /// Lattice resolutions to time (cells along the longer side).
    #[arg(long, value_delimiter = ',', default_value = "120,240,400,600")]
    pub cells: Vec<usize>,
    /// Sampling budgets to time (free samples).
    #[arg(long, value_delimiter = ',', default_value = "1000,3000,10000")]
    pub samples: Vec<usize>,
    /// Timed repetitions (the median is printed).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
}

/// Runs `bench-mee`: error and time per query on the U-cage problem, beside OMPL's BIT*.
pub fn bench(a: BenchMeeArgs, out: &mut impl Write) -> Result<(), String> {
    if a.repeats == 0 || a.repeats > 1000 {
        return Err("--repeats must be in 1..=1000".into());
    }
    if let Some(c) = a.cells.iter().find(|c| !(4..=4000).contains(*c)) {
        return Err(format!("--cells {c}: each must be in 4..=4000"));
    }
    if let Some(n) = a.samples.iter().find(|n| !(10..=1_000_000).contains(*n)) {
        return Err(format!("--samples {n}: each must be in 10..=1000000"));
    }
    let p = u_cage_benchmark();
    let median = |f: &dyn Fn() -> Solution| {
        let mut times = vec![];
        let mut last = None;
        for _ in 0..a.repeats {
            let t = Instant::now();
            last = Some(f());
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        (last.expect("repeats >= 1"), times[times.len() / 2])
    };
    let w = |out: &mut dyn Write, s: String| writeln!(out, "{s}").map_err(|e| e.to_string());
    w(
        out,
        format!(
            "U-cage escape (disk r 0.1 at (0, 0.5), walls to y = 2.0, goal (2.5, 0.5)); analytic MEE {UCAGE_ANALYTIC}; median of {} runs",
            a.repeats
        ),
    )?;
    w(
        out,
        "solver                     MEE        error     time".into(),
    )?;
    for &cells in &a.cells {
        let cfg = GridConfig { cells, angles: 1 };
        let (s, ms) = median(&|| solve_grid(&p, &cfg));
        w(out, row(&format!("grid, {cells} cells"), s.energy, ms))?;
    }
    for &samples in &a.samples {
        let cfg = SamplingConfig {
            samples,
            ..SamplingConfig::default()
        };
        let (s, ms) = median(&|| solve_sampling(&p, &cfg));
        w(
            out,
            row(&format!("sampling, {samples} samples"), s.energy, ms),
        )?;
    }
    w(out, "OMPL BIT* (Python bindings, measured by the issue's author on this kind of machine): first solution 19 ms +18.8 %, 1 s +0.92 %, 5 s +0.35 %".into())
}

fn row(name: &str, energy: Option<f64>, ms: f64) -> String {
    match energy {
        Some(e) => format!(
            "{name:<26} {e:<10.5} {:+7.2} %  {ms:8.2} ms",
            100.0 * (e - UCAGE_ANALYTIC) / UCAGE_ANALYTIC
        ),
        None => format!("{name:<26} no escape             {ms:8.2} ms"),
    }
}
