//! Training curves over seeds: `codesign train` folders grouped by what they were trained with
//! (w/ or w/o MEE, the disturbance sigma, the reward form, from each config.json; runs pool
//! only when their whole config.json is the same), each group drawn as the mean
//! success of recent training episodes against environment steps with its spread over seeds
//! (lowest to highest) shaded, and written as `curves.csv`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::io::write_atomically;
use crate::plot::{Band, LinePlot, Series, condition_color, range, register_font, write_lines};
use crate::runs::train::METRICS;
use crate::workflow::report::{csv_columns, distinct_labels, run_trained};

/// What to draw.
#[derive(Clone, Debug)]
pub struct Curves {
    /// `codesign train` folders (one per seed and condition).
    pub runs: Vec<PathBuf>,
    /// The figure's title.
    pub title: String,
    /// Where to write `<out>.svg`, `<out>.png` and `<out>.csv` (no extension).
    pub out: PathBuf,
}

/// One condition's curve: per update, steps, and the seeds' mean, lowest and highest success.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The condition, as the report labels it.
    pub label: String,
    /// w/ MEE, and disturbed in training.
    pub condition: (bool, bool),
    /// The seeds' folders.
    pub runs: Vec<PathBuf>,
    /// `(steps, mean, lowest, highest)` per update, up to the shortest run.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// The runs of one condition, their curves cut to the shortest.
fn group(label: String, condition: (bool, bool), runs: Vec<PathBuf>) -> Result<Group> {
    let curves: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|r| csv_columns(&r.join(METRICS), "steps", "success_rate"))
        .collect::<Result<_>>()?;
    let n = curves.iter().map(Vec::len).min().unwrap_or(0);
    let points = (0..n)
        .map(|i| {
            let ys: Vec<f64> = curves.iter().map(|c| c[i].1).collect();
            let mean = ys.iter().sum::<f64>() / ys.len() as f64;
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (curves[0][i].0, mean, lo, hi)
        })
        .collect();
    Ok(Group {
        label,
        condition,
        runs,
        points,
    })
}

/// Groups `runs` by condition, in a stable order (w/ MEE first).
pub fn groups(runs: &[PathBuf]) -> Result<Vec<Group>> {
    if runs.is_empty() {
        return Err(Error::Request("no training runs given".into()));
    }
    // By condition, then by the whole training config: runs pool only when theirs are equal.
    type Key = (bool, u64, String);
    let mut by: BTreeMap<Key, (String, Vec<PathBuf>)> = BTreeMap::new();
    for r in runs {
        let t = run_trained(r)?;
        let label = t.label();
        by.entry((!t.mee, t.sigma.to_bits(), t.config))
            .or_insert_with(|| (label, Vec::new()))
            .1
            .push(r.clone());
    }
    distinct_labels(
        by.values()
            .map(|(label, runs)| (label.as_str(), runs[0].as_path())),
    )?;
    by.into_iter()
        .map(|((no_mee, sigma, _), (label, runs))| {
            let n = runs.len();
            group(
                format!("{label} ({n} seed{})", if n == 1 { "" } else { "s" }),
                (!no_mee, f64::from_bits(sigma) > 0.0),
                runs,
            )
        })
        .collect()
}

/// Draws the curves and writes their table; returns the groups.
pub fn run(c: &Curves) -> Result<Vec<Group>> {
    let groups = groups(&c.runs)?;
    let mut csv = String::from("condition,steps,seeds,mean,lowest,highest\n");
    for g in &groups {
        for (steps, mean, lo, hi) in &g.points {
            csv.push_str(&format!(
                "{},{steps},{},{mean},{lo},{hi}\n",
                g.label.replace(',', ";"),
                g.runs.len()
            ));
        }
    }
    write_atomically(&c.out.with_extension("csv"), csv.as_bytes())?;
    let color = |g: &Group| condition_color(g.condition.0, g.condition.1);
    let plot = LinePlot {
        title: c.title.clone(),
        x_label: "environment steps".into(),
        y_label: "success rate of recent training episodes".into(),
        x: range(
            groups.iter().flat_map(|g| g.points.iter().map(|p| p.0)),
            Some(0.0),
        ),
        y: (0.0, 1.0),
        series: groups
            .iter()
            .map(|g| Series {
                label: if g.runs.len() > 1 {
                    format!("{}: mean, lowest to highest shaded", g.label)
                } else {
                    g.label.clone()
                },
                points: g.points.iter().map(|p| (p.0, p.1)).collect(),
                color: color(g),
                line: true,
                markers: false,
            })
            .collect(),
        bands: groups
            .iter()
            .filter(|g| g.runs.len() > 1)
            .map(|g| Band {
                points: g.points.iter().map(|p| (p.0, p.2, p.3)).collect(),
                color: color(g),
            })
            .collect(),
    };
    write_lines(&c.out, register_font().is_ok(), &plot)?;
    Ok(groups)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run folder with a config of `mee_weight` and `sigma` and these success rates.
    fn run_dir(name: &str, mee_weight: f64, sigma: f64, success: &[f64]) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("codesign-curves-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join(crate::runs::train::CONFIG),
            format!("{{\"mee_weight\": {mee_weight}, \"sigma\": {sigma}}}"),
        )
        .unwrap();
        let mut csv = String::from("update,steps,success_rate\n");
        for (i, s) in success.iter().enumerate() {
            csv.push_str(&format!("{},{},{s}\n", i + 1, (i + 1) * 100));
        }
        std::fs::write(dir.join(METRICS), csv).unwrap();
        dir
    }

    #[test]
    fn seeds_of_a_condition_give_mean_lowest_and_highest_up_to_the_shortest_run() {
        let runs = vec![
            run_dir("b1", 0.0, 0.5, &[0.0, 0.2]),
            run_dir("a1", 1.0, 0.5, &[0.1, 0.5, 0.9]),
            run_dir("a2", 1.0, 0.5, &[0.3, 0.7]),
        ];
        let g = groups(&runs).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].condition, (true, true), "w/ MEE first");
        assert_eq!(g[0].runs.len(), 2);
        assert_eq!(g[0].points.len(), 2, "cut to the shortest seed");
        let (steps, mean, lo, hi) = g[0].points[1];
        assert_eq!(steps, 200.0);
        assert!((mean - 0.6).abs() < 1e-12 && lo == 0.5 && hi == 0.7);
        assert!(g[0].label.starts_with("w/ MEE") && g[0].label.ends_with("(2 seeds)"));
        assert_eq!(
            g[1].points,
            vec![(100.0, 0.0, 0.0, 0.0), (200.0, 0.2, 0.2, 0.2)]
        );
        let out = std::env::temp_dir().join(format!("codesign-curves-{}-fig", std::process::id()));
        run(&Curves {
            runs: runs.clone(),
            title: "t".into(),
            out: out.clone(),
        })
        .unwrap();
        assert!(out.with_extension("svg").exists());
        let csv = std::fs::read_to_string(out.with_extension("csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 2 + 2);
        for r in runs {
            let _ = std::fs::remove_dir_all(r);
        }
        assert!(groups(&[]).is_err());
    }
}
