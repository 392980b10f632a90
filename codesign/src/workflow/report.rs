//! The report as a library call: plots (SVG and PNG) and one `report.html` for a `codesign
//! pipeline` folder: training success against steps, success against disturbance sigma beside
//! the paper's curves, and the design MTBO recommended at each iteration drawn as the tool's
//! outline; with a `codesign table` folder, the MTBO/BO/GA table beside the paper's.
//!
//! PNG text needs a TrueType font (`crate::plot`). Without one the SVGs are still written and
//! the page says why the PNGs are missing.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use shared::task::{DisturbanceKind, TaskId};

use crate::bo::rollouts::design_values;
use crate::env::task::Shaping;
use crate::error::{Error, Result};
use crate::io::{read_bounded, write_atomically};
use crate::plot::{
    DrawError, LinePlot, PAPER_COLORS, Series, both, condition_color, draw_designs, range,
    register_font, write_lines,
};
use crate::runs::pipeline;
use crate::runs::train::{CONFIG, METRICS};

/// One report: the pipeline folder, and what to draw beside it.
#[derive(Clone, Debug)]
pub struct Report {
    /// A `codesign pipeline` folder (train/metrics.csv, mtbo/, sweep.csv, summary.json).
    pub dir: PathBuf,
    /// The paper's figures; `None`: the ones shipped with codesign.
    pub paper: Option<PathBuf>,
    /// A `codesign table` folder: its table.md goes into the page, its Q beside the paper's
    /// into a figure.
    pub table: Option<PathBuf>,
    /// Other `codesign train` folders whose training curves join the pipeline's, labelled
    /// from their config.json.
    pub compare: Vec<PathBuf>,
}

/// What a training run was trained with, from its config.json.
pub(crate) struct Trained {
    /// w/ MEE (`mee_weight` > 0).
    pub mee: bool,
    /// The training disturbance's sigma.
    pub sigma: f64,
    /// The reward form (`shaping`; ours when left out).
    pub shaping: Shaping,
    /// The whole file, parsed and printed again: runs pool as seeds of one condition only when
    /// theirs are the same.
    pub config: String,
}

impl Trained {
    /// The condition's label: "w/ MEE, disturbance 0.5", with the reward form where it is not
    /// ours ("w/ MEE, disturbance 0.5, rest shaping").
    pub fn label(&self) -> String {
        let mut label = format!(
            "{}, {}",
            if self.mee { "w/ MEE" } else { "w/o MEE" },
            if self.sigma > 0.0 {
                format!("disturbance {}", self.sigma)
            } else {
                "no disturbance".into()
            }
        );
        if !self.shaping.is_ours() {
            label.push_str(&format!(", {} shaping", self.shaping.name()));
        }
        label
    }
}

/// What the training run in `dir` was trained with.
pub(crate) fn run_trained(dir: &Path) -> Result<Trained> {
    let path = dir.join(CONFIG);
    let text = read_text(&path)?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::file(&path, e))?;
    let field = |name: &str| {
        v[name]
            .as_f64()
            .ok_or_else(|| Error::file(&path, format!("no number '{name}'")))
    };
    let shaping = match &v["shaping"] {
        serde_json::Value::Null => Shaping::Ours,
        other => serde::Deserialize::deserialize(other).map_err(|e| {
            Error::file(
                &path,
                format!("'shaping' is {other}, not a reward form: {e}"),
            )
        })?,
    };
    Ok(Trained {
        mee: field("mee_weight")? > 0.0,
        sigma: field("sigma")?,
        shaping,
        config: v.to_string(),
    })
}

pub(crate) fn run_label(dir: &Path) -> Result<String> {
    Ok(run_trained(dir)?.label())
}

/// Refuses two groups of runs that would be drawn under one label though their training
/// configs differ (e.g. two learning rates): `groups` gives each group's label and a run of it.
pub(crate) fn distinct_labels<'a>(groups: impl Iterator<Item = (&'a str, &'a Path)>) -> Result<()> {
    let mut seen: Vec<(&str, &Path)> = Vec::new();
    for (label, run) in groups {
        if let Some((_, other)) = seen.iter().find(|(l, _)| *l == label) {
            return Err(Error::Request(format!(
                "{} and {} would be drawn as one condition, \"{label}\", but their {CONFIG} differ \
                 in more than that: draw them in separate figures",
                other.display(),
                run.display()
            )));
        }
        seen.push((label, run));
    }
    Ok(())
}

/// The colour of a run's curves, by what it was trained with.
pub(crate) fn run_color(dir: &Path) -> Result<RGBColor> {
    let t = run_trained(dir)?;
    Ok(condition_color(t.mee, t.sigma > 0.0))
}

/// Success against disturbance: `ours` (labelled and coloured by the caller) beside the
/// paper's curves for `task` (from `paper`, or the ones shipped with codesign).
pub(crate) fn sweep_plot(
    task: TaskId,
    mut series: Vec<Series>,
    paper: Option<&Path>,
) -> Result<LinePlot> {
    let unit = match task.spec().disturbance.kind {
        DisturbanceKind::VelocityKickX => "m/s velocity kick per draw",
        DisturbanceKind::ForceXY | DisturbanceKind::ForceXYZ => "N per draw",
    };
    let paper = crate::paper::PaperFigures::load(paper)?;
    for (label, c) in paper.sweeps(task) {
        series.push(Series {
            label: format!("paper: {label}"),
            points: c
                .sigma
                .iter()
                .copied()
                .zip(c.success.iter().copied())
                .collect(),
            // The paper's labels: "w/ MEE, w/ dist.", "w/o MEE, w/o dist.", ...
            color: condition_color(label.contains("w/ MEE"), label.contains("w/ dist")),
            line: true,
            markers: false,
        });
    }
    Ok(LinePlot {
        title: format!("{task}: success against disturbance"),
        x_label: format!("disturbance sigma ({unit})"),
        y_label: "success rate".into(),
        x: range(
            series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
            Some(0.0),
        ),
        y: (0.0, 1.0),
        series,
        bands: Vec::new(),
    })
}

/// The sweep figure of trained runs: each `(run folder, sweep.csv)` as one curve, labelled and
/// coloured by what the run was trained with, beside the paper's curves; writes `<out>.svg`
/// (and `.png` with a font) and the curves' points as `<out>.csv` (`curve,sigma,success_rate`),
/// and returns the curves, ours first, then the paper's.
pub fn sweep_figure(
    task: TaskId,
    sweeps: &[(PathBuf, PathBuf)],
    pool: bool,
    paper: Option<&Path>,
    out: &Path,
) -> Result<Vec<Series>> {
    if sweeps.is_empty() {
        return Err(Error::Request("no sweeps given".into()));
    }
    let series = if pool {
        pooled_series(sweeps)?
    } else {
        sweeps
            .iter()
            .map(|(run, csv)| {
                Ok(Series {
                    label: format!("ours: {} ({})", run_label(run)?, run.display()),
                    points: csv_columns(csv, "sigma", "success_rate")?,
                    color: run_color(run)?,
                    line: true,
                    markers: true,
                })
            })
            .collect::<Result<Vec<_>>>()?
    };
    let plot = sweep_plot(task, series, paper)?;
    write_lines(out, register_font().is_ok(), &plot)?;
    write_atomically(
        &out.with_extension("csv"),
        curves_csv(&plot.series).as_bytes(),
    )?;
    Ok(plot.series)
}

/// The curves' points, one row per point: `curve,sigma,success_rate` (the label quoted).
fn curves_csv(series: &[Series]) -> String {
    let mut csv = String::from("curve,sigma,success_rate\n");
    for s in series {
        let label = s.label.replace('"', "\"\"");
        for (x, y) in &s.points {
            csv.push_str(&format!("\"{label}\",{x},{y:.4}\n"));
        }
    }
    csv
}

/// One curve per training condition: the sweeps of its runs (seeds) pooled, each point the
/// successes over the episodes of every run at that sigma (the paper's 250 rollouts per point
/// are 50 per seed over five seeds). The runs of a condition must share their sigmas.
fn pooled_series(sweeps: &[(PathBuf, PathBuf)]) -> Result<Vec<Series>> {
    /// One condition's runs pooled, in first-seen order.
    struct Pool<'a> {
        trained: Trained,
        run: &'a Path,
        sigmas: Vec<f64>,
        successes: Vec<f64>,
        episodes: Vec<f64>,
        runs: usize,
    }
    let mut pools: Vec<Pool> = Vec::new();
    for (run, csv) in sweeps {
        let trained = run_trained(run)?;
        let successes = csv_columns(csv, "sigma", "successes")?;
        let episodes = csv_columns(csv, "sigma", "episodes")?;
        let sigmas: Vec<f64> = successes.iter().map(|p| p.0).collect();
        match pools
            .iter_mut()
            .find(|p| p.trained.config == trained.config)
        {
            Some(p) => {
                if p.sigmas != sigmas {
                    return Err(Error::file(
                        csv,
                        format!(
                            "its sigmas {sigmas:?} differ from those of the other runs of its condition ({:?})",
                            p.sigmas
                        ),
                    ));
                }
                for (k, (s, e)) in successes.iter().zip(&episodes).enumerate() {
                    p.successes[k] += s.1;
                    p.episodes[k] += e.1;
                }
                p.runs += 1;
            }
            None => pools.push(Pool {
                trained,
                run,
                sigmas,
                successes: successes.iter().map(|p| p.1).collect(),
                episodes: episodes.iter().map(|p| p.1).collect(),
                runs: 1,
            }),
        }
    }
    let labels: Vec<String> = pools.iter().map(|p| p.trained.label()).collect();
    distinct_labels(
        labels
            .iter()
            .map(String::as_str)
            .zip(pools.iter().map(|p| p.run)),
    )?;
    Ok(pools
        .into_iter()
        .zip(labels)
        .map(|(p, label)| {
            let per_point = p.episodes.first().copied().unwrap_or(0.0);
            Series {
                label: format!(
                    "ours: {label} ({} seed{} pooled, {per_point:.0} episodes per point)",
                    p.runs,
                    if p.runs == 1 { "" } else { "s" }
                ),
                points: p
                    .sigmas
                    .iter()
                    .zip(p.successes.iter().zip(&p.episodes))
                    .map(|(x, (s, e))| (*x, if *e > 0.0 { s / e } else { 0.0 }))
                    .collect(),
                color: condition_color(p.trained.mee, p.trained.sigma > 0.0),
                line: true,
                markers: true,
            }
        })
        .collect())
}

/// One (method, reward) row of a `codesign table` folder.
#[derive(Clone, Debug, PartialEq)]
struct TableRow {
    label: String,
    q: f64,
    std: f64,
    /// The paper's Q and std.
    paper: Option<(f64, f64)>,
}

/// Q of each (method, reward) row of a `codesign table` folder beside the paper's.
fn draw_table<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    task: TaskId,
    rows: &[TableRow],
) -> std::result::Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let n = rows.len();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{task}: Q of the searches, ours beside the paper's"),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..1.05)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|v| {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < n {
                rows[k as usize].label.clone()
            } else {
                String::new()
            }
        })
        .disable_x_mesh()
        .x_desc("method and reward")
        .y_desc("Q: test success of the best designs (mean +- std)")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    let ours = PAPER_COLORS[0];
    let paper = PAPER_COLORS[1];
    let bar = |x: f64, w: f64, h: f64, c: RGBColor| {
        Rectangle::new([(x - w / 2.0, 0.0), (x + w / 2.0, h)], c.filled())
    };
    let whisker = |x: f64, lo: f64, hi: f64| {
        PathElement::new(
            vec![(x, lo.max(0.0)), (x, hi.min(1.05))],
            BLACK.stroke_width(2),
        )
    };
    chart
        .draw_series(
            rows.iter()
                .enumerate()
                .map(|(k, r)| bar(k as f64 - 0.18, 0.34, r.q, ours)),
        )
        .map_err(e)?
        .label("ours")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], ours.filled()));
    chart
        .draw_series(
            rows.iter()
                .enumerate()
                .map(|(k, r)| whisker(k as f64 - 0.18, r.q - r.std, r.q + r.std)),
        )
        .map_err(e)?;
    chart
        .draw_series(
            rows.iter()
                .enumerate()
                .filter_map(|(k, r)| r.paper.map(|(q, _)| bar(k as f64 + 0.18, 0.34, q, paper))),
        )
        .map_err(e)?
        .label("paper")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], paper.filled()));
    chart
        .draw_series(rows.iter().enumerate().filter_map(|(k, r)| {
            r.paper
                .filter(|(_, sd)| *sd > 0.0)
                .map(|(q, sd)| whisker(k as f64 + 0.18, q - sd, q + sd))
        }))
        .map_err(e)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

/// The rows of a `codesign table` folder's table.json.
fn table_rows(dir: &Path) -> Result<Vec<TableRow>> {
    let table = crate::runs::table::load_table(dir)?;
    Ok(table
        .rows
        .iter()
        .map(|r| TableRow {
            label: format!(
                "{} {} MEE",
                r.method.name().to_uppercase(),
                if r.with_mee { "w/" } else { "w/o" }
            ),
            q: r.q_mean,
            std: r.q_std,
            paper: r.paper,
        })
        .collect())
}

fn read_text(path: &Path) -> Result<String> {
    let bytes = read_bounded(path, 64 << 20, "report input")?;
    String::from_utf8(bytes).map_err(|_| Error::file(path, "not UTF-8 text"))
}

/// `(x, y)` columns of a CSV with a header, by name; rows that do not parse are errors.
pub(crate) fn csv_columns(path: &Path, x: &str, y: &str) -> Result<Vec<(f64, f64)>> {
    let text = read_text(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| Error::file(path, format!("no column '{name}'")))
    };
    let (ix, iy) = (col(x)?, col(y)?);
    lines
        .enumerate()
        .map(|(k, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let get = |i: usize| {
                f.get(i)
                    .and_then(|v| v.parse::<f64>().ok())
                    .ok_or_else(|| Error::file(path, format!("line {}: bad value", k + 2)))
            };
            Ok((get(ix)?, get(iy)?))
        })
        .collect()
}

/// Draws the figures and writes `report.html`; returns the page's path.
pub fn run(a: &Report) -> Result<PathBuf> {
    let search = a.dir.join(pipeline::SEARCH);
    let run = crate::runs::optimize::load_run(&search)?;
    let task: TaskId = run
        .task_id()
        .map_err(|e| Error::file(search.join(crate::runs::optimize::STATE), e))?;
    let png = register_font();
    let figures = a.dir.join(pipeline::FIGURES);
    crate::io::create_dir(&figures)?;

    // Training success against steps.
    let train = csv_columns(
        &a.dir.join(pipeline::TRAIN).join(METRICS),
        "steps",
        "success_rate",
    )?;
    let mut curves = vec![Series {
        label: format!("this run ({})", run_label(&a.dir.join(pipeline::TRAIN))?),
        points: train,
        color: run_color(&a.dir.join(pipeline::TRAIN))?,
        line: true,
        markers: false,
    }];
    // The pipeline's own ablations (`pipeline --ablations`), then the runs asked for.
    // The ablations are named by their folder in the pipeline's, the other runs as given.
    let ablations = pipeline::ABLATIONS
        .iter()
        .map(|ab| (a.dir.join(ab.dir), ab.dir.to_string()))
        .filter(|(d, _)| d.join(METRICS).exists());
    let compare: Vec<(PathBuf, String)> = ablations
        .chain(
            a.compare
                .iter()
                .map(|d| (d.clone(), d.display().to_string())),
        )
        .collect();
    // Coloured by condition; a run whose colour is taken already gets markers too.
    for (dir, name) in &compare {
        let color = run_color(dir)?;
        let taken = curves.iter().any(|c| c.color == color);
        curves.push(Series {
            label: format!("{name} ({})", run_label(dir)?),
            points: csv_columns(&dir.join(METRICS), "steps", "success_rate")?,
            color,
            line: true,
            markers: taken,
        });
    }
    let training = LinePlot {
        title: format!("{task}: training success"),
        x_label: "environment steps".into(),
        y_label: "success rate of recent training episodes".into(),
        x: range(
            curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)),
            Some(0.0),
        ),
        y: (0.0, 1.0),
        series: curves,
        bands: Vec::new(),
    };
    write_lines(&figures.join("training"), png.is_ok(), &training)?;

    // Success against disturbance, beside the paper's curves.
    let sweep = csv_columns(&a.dir.join(pipeline::SWEEP), "sigma", "success_rate")?;
    let mut series = vec![Series {
        label: format!(
            "ours: {}, int8 blob, chosen design",
            run_label(&a.dir.join(pipeline::TRAIN))?
        ),
        points: sweep,
        color: run_color(&a.dir.join(pipeline::TRAIN))?,
        line: true,
        markers: true,
    }];
    // Ours with markers, the paper's without; one colour per condition for both.
    for ab in &pipeline::ABLATIONS {
        let csv = a.dir.join(ab.sweep_csv());
        if csv.exists() {
            series.push(Series {
                label: format!(
                    "ours: {}, float, chosen design",
                    run_label(&a.dir.join(ab.dir))?
                ),
                points: csv_columns(&csv, "sigma", "success_rate")?,
                color: run_color(&a.dir.join(ab.dir))?,
                line: true,
                markers: true,
            });
        }
    }
    let sweep_plot = sweep_plot(task, series, a.paper.as_deref())?;
    write_lines(&figures.join("sweep"), png.is_ok(), &sweep_plot)?;

    // The recommendation of every MTBO iteration, drawn.
    let designs: Vec<Vec<f64>> = run
        .search
        .iterations
        .iter()
        .map(|it| design_values(task, &it.best_design))
        .collect();
    // Designs drawn as the tool, into figures/<name>.{svg,png}.
    let tools = |name: &str, designs: &[Vec<f64>], caption: &str, last: &str| {
        both(
            &figures.join(name),
            png.is_ok(),
            |r| draw_designs(r, task, designs, caption, last),
            |r| draw_designs(r, task, designs, caption, last),
        )
    };
    tools(
        "designs",
        &designs,
        &format!("{task}: recommended design per MTBO iteration (light: early, red: final)"),
        "final recommendation",
    )?;
    // The chosen design alone, for the summary.
    let summary: Option<pipeline::Summary> = match read_text(&a.dir.join(pipeline::SUMMARY)) {
        Ok(text) => Some(
            serde_json::from_str(&text)
                .map_err(|e| Error::file(a.dir.join(pipeline::SUMMARY), e))?,
        ),
        Err(_) => None,
    };
    if let Some(s) = &summary {
        tools(
            "chosen",
            std::slice::from_ref(&s.morphology),
            &format!("{task}: the chosen design"),
            "chosen design",
        )?;
    }

    if let Some(t) = &a.table {
        let rows = table_rows(t)?;
        both(
            &figures.join("table"),
            png.is_ok(),
            |r| draw_table(r, task, &rows),
            |r| draw_table(r, task, &rows),
        )?;
    }

    // The page.
    let details = read_text(&a.dir.join(pipeline::REPORT_MD)).unwrap_or_default();
    let table = match &a.table {
        Some(t) => read_text(&t.join("table.md"))?,
        None => String::new(),
    };
    let html = page(
        task,
        png.as_ref().err().map(|e| e.to_string()),
        summary.as_ref(),
        &details,
        &table,
    );
    let page = a.dir.join(pipeline::REPORT_HTML);
    write_atomically(&page, html.as_bytes())?;
    Ok(page)
}

/// `s` with the characters HTML gives meaning to escaped.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// `report.html`: the summary first (the chosen design drawn, the blob's success with its 95 %
/// interval beside a random policy's), a table of contents, then each figure with what it
/// shows. `no_png` says why the page shows SVG figures only.
fn page(
    task: TaskId,
    no_png: Option<String>,
    summary: Option<&pipeline::Summary>,
    details: &str,
    table: &str,
) -> String {
    let ext = if no_png.is_some() { "svg" } else { "png" };
    let img = |name: &str, alt: &str| {
        let svg_link = if no_png.is_some() {
            String::new()
        } else {
            format!(" <a href=\"figures/{name}.svg\">SVG</a>")
        };
        format!(
            "<figure><img src=\"figures/{name}.{ext}\" alt=\"{alt}\" width=\"900\" height=\"560\">\
             <figcaption>{alt}.{svg_link}</figcaption></figure>\n"
        )
    };
    let mut sections = vec![("summary", "Summary")];
    sections.extend([
        (
            "disturbance",
            "Success against disturbance, beside the paper's",
        ),
        ("training", "Training"),
        ("designs", "Design search"),
    ]);
    if !table.is_empty() {
        sections.push(("methods", "MTBO, BO and GA"));
    }
    sections.push(("details", "Details"));

    let mut html = format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>CageCoOpt report: {task}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1200px;margin:1.5em auto;padding:0 1em;line-height:1.4}}\
         img{{max-width:100%;height:auto}}figure{{margin:1em 0}}figcaption{{color:#444;font-size:0.9em}}\
         .summary{{display:flex;flex-wrap:wrap;gap:1.5em;align-items:flex-start}}\
         .summary figure{{flex:0 1 520px;margin:0}}.summary div{{flex:1 1 400px}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:0.25em 0.6em;text-align:left}}\
         nav{{background:#f4f4f4;padding:0.5em 1em;display:inline-block}}\
         pre{{background:#f4f4f4;padding:1em;overflow-x:auto}}</style>\n\
         </head><body>\n<h1>CageCoOpt report: {task}</h1>\n"
    );
    if let Some(why) = &no_png {
        html.push_str(&format!(
            "<p><em>PNG figures not drawn: {}</em></p>\n",
            escape(why)
        ));
    }
    html.push_str("<nav><strong>Contents</strong><ol>");
    for (id, title) in &sections {
        html.push_str(&format!("<li><a href=\"#{id}\">{title}</a></li>"));
    }
    html.push_str("</ol></nav>\n");

    html.push_str("<h2 id=\"summary\">Summary</h2>\n");
    match summary {
        Some(s) => {
            let design: Vec<String> = s
                .names
                .iter()
                .zip(&s.morphology)
                .map(|(n, v)| format!("{} = {v:.4}", escape(n)))
                .collect();
            let row = |name: &str, e: &crate::eval::EvalResult| {
                format!(
                    "<tr><td>{name}</td><td><strong>{:.3}</strong></td><td>{:.3} to {:.3}</td><td>{}</td><td>{:.4}</td></tr>",
                    e.success_rate, e.ci_low, e.ci_high, e.episodes, e.mean_mee
                )
            };
            html.push_str("<div class=\"summary\">");
            html.push_str(&img("chosen", &format!("The chosen design: {}", design.join(", "))));
            html.push_str(&format!(
                "<div><p>The chosen design <strong>{}</strong>, from MTBO over {} rollouts, with the \
                 universal policy trained for {} steps ({} budget).</p>\
                 <table><tr><th>policy on the chosen design</th><th>success</th><th>95 % interval</th>\
                 <th>episodes</th><th>mean MEE (J)</th></tr>{}{}</table>\
                 <p>Under the training disturbance, random shapes. The blob: <code>{}</code>.</p></div>",
                design.join(", "),
                s.search_rollouts,
                s.training_steps,
                escape(&s.budget),
                row("int8 blob", &s.blob),
                row("random actions", &s.random_policy),
                escape(&s.blob_path)
            ));
            html.push_str("</div>\n");
        }
        None => html.push_str(
            "<p><em>No summary.json in this folder yet: the pipeline has not reached its end.</em></p>\n",
        ),
    }
    // The paper's figure beside ours, still in the summary: the result a reader came for.
    html.push_str("<h3 id=\"disturbance\">Success against disturbance, beside the paper's</h3>\n");
    html.push_str(&img(
        "sweep",
        "Success against the disturbance sigma: ours with markers, the paper's curves without, one colour per training condition",
    ));
    html.push_str("<h2 id=\"training\">Training</h2>\n");
    html.push_str(&img(
        "training",
        "Training success against environment steps, this run beside the others given",
    ));
    html.push_str("<h2 id=\"designs\">Design search</h2>\n");
    html.push_str(&img(
        "designs",
        "The design MTBO recommended at every iteration, drawn as the tool (light: early, red: final)",
    ));
    if !table.is_empty() {
        html.push_str("<h2 id=\"methods\">MTBO, BO and GA</h2>\n");
        html.push_str(&img(
            "table",
            "Q of MTBO, BO and GA, w/ and w/o MEE, beside the paper's",
        ));
        html.push_str(&format!("<pre>{}</pre>\n", escape(table)));
    }
    html.push_str(&format!(
        "<h2 id=\"details\">Details</h2>\n<pre>{}</pre>\n</body></html>\n",
        escape(details)
    ));
    html
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("codesign-report-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn runs_are_labelled_from_their_config_and_bad_configs_are_named() {
        // Their colours follow the condition, the same for every run trained so.
        let d = temp("color");
        std::fs::write(
            d.join("config.json"),
            r#"{"mee_weight": 0.25, "sigma": 0.5}"#,
        )
        .unwrap();
        assert_eq!(run_color(&d).unwrap(), condition_color(true, true));
        assert_ne!(condition_color(true, true), condition_color(false, true));
        assert_ne!(condition_color(true, false), condition_color(false, false));
        let d = temp("label");
        std::fs::write(
            d.join("config.json"),
            r#"{"mee_weight": 0.0, "sigma": 0.5}"#,
        )
        .unwrap();
        assert_eq!(run_label(&d).unwrap(), "w/o MEE, disturbance 0.5");
        std::fs::write(d.join("config.json"), r#"{"mee_weight": 1.0, "sigma": 0}"#).unwrap();
        assert_eq!(run_label(&d).unwrap(), "w/ MEE, no disturbance");
        std::fs::write(d.join("config.json"), r#"{"sigma": 0}"#).unwrap();
        let e = run_label(&d).unwrap_err();
        let e = e.to_string();
        assert!(e.contains("config.json") && e.contains("mee_weight"), "{e}");
    }

    #[test]
    fn table_rows_carry_ours_and_the_papers_q() {
        use crate::bo::Method;
        use crate::runs::table::{Row, TABLE_JSON, Table};
        let d = temp("table");
        let row_of = |method, with_mee, q_mean, q_std, paper| Row {
            method,
            with_mee,
            q_mean,
            q_std,
            searches: vec![],
            paper,
            episodes: 20,
            test_episodes: 25,
        };
        let table = Table {
            task: "vpush".into(),
            rows: vec![
                row_of(Method::Mtbo, true, 0.9, 0.05, Some((0.91, 0.06))),
                row_of(Method::Ga, false, 0.7, 0.1, None),
            ],
            n_roll: vec![],
            sampling: crate::eval::Sampling::Stochastic,
        };
        std::fs::write(d.join(TABLE_JSON), serde_json::to_vec(&table).unwrap()).unwrap();
        let rows = table_rows(&d).unwrap();
        let row = |label: &str, q, std, paper| TableRow {
            label: label.into(),
            q,
            std,
            paper,
        };
        assert_eq!(rows[0], row("MTBO w/ MEE", 0.9, 0.05, Some((0.91, 0.06))));
        assert_eq!(rows[1], row("GA w/o MEE", 0.7, 0.1, None));
        // A table.json that is not a table is refused, naming the file and the missing field.
        std::fs::write(d.join(TABLE_JSON), r#"{"rows": [{"method": "bo"}]}"#).unwrap();
        let e = table_rows(&d).unwrap_err();
        let e = e.to_string();
        assert!(e.contains(TABLE_JSON) && e.contains("with_mee"), "{e}");
    }

    #[test]
    fn a_sweep_figure_draws_each_run_beside_the_papers_curves() {
        let d = temp("sweep-figure");
        let run = d.join("run");
        std::fs::create_dir_all(&run).unwrap();
        std::fs::write(run.join(CONFIG), r#"{"mee_weight": 10.0, "sigma": 0.1}"#).unwrap();
        let csv = d.join("sweep.csv");
        std::fs::write(&csv, "sigma,success_rate\n0,0.9\n1.2,0.4\n2.4,0.1\n").unwrap();
        let out = d.join("figure");
        let curves = sweep_figure(TaskId::Scoop, &[(run.clone(), csv)], false, None, &out).unwrap();
        assert_eq!(curves[0].points, vec![(0.0, 0.9), (1.2, 0.4), (2.4, 0.1)]);
        assert!(curves[1..].iter().all(|c| c.label.starts_with("paper: ")));
        let table = std::fs::read_to_string(out.with_extension("csv")).unwrap();
        let mut rows = table.lines();
        assert_eq!(rows.next(), Some("curve,sigma,success_rate"));
        assert!(rows.next().unwrap().ends_with("\",0,0.9000"), "{table}");
        assert_eq!(
            table.lines().count(),
            1 + curves.iter().map(|c| c.points.len()).sum::<usize>()
        );
        let svg = std::fs::read_to_string(out.with_extension("svg")).unwrap();
        assert!(
            svg.contains("w/ MEE, disturbance 0.1"),
            "our curve is labelled by its run"
        );
        assert!(
            svg.contains("paper: w/ MEE, w/ dist."),
            "the paper's curves are beside"
        );
        assert!(sweep_figure(TaskId::Scoop, &[], false, None, &out).is_err());
        let bad = d.join("bad.csv");
        std::fs::write(&bad, "sigma,success\n0,1\n").unwrap();
        assert!(sweep_figure(TaskId::Scoop, &[(run, bad)], false, None, &out).is_err());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn pooled_sweeps_sum_the_successes_of_a_conditions_seeds() {
        let d = temp("sweep-pool");
        // A run folder whose config.json has `mee_weight`, `sigma` and the fields `extra`.
        let run_with = |name: &str, mee: f64, sigma: f64, extra: &str| {
            let r = d.join(name);
            std::fs::create_dir_all(&r).unwrap();
            std::fs::write(
                r.join(CONFIG),
                format!(r#"{{"mee_weight": {mee}, "sigma": {sigma}{extra}}}"#),
            )
            .unwrap();
            r
        };
        let run = |name: &str, mee: f64, sigma: f64| run_with(name, mee, sigma, "");
        let csv = |name: &str, rows: &str| {
            let p = d.join(name);
            std::fs::write(&p, format!("sigma,episodes,successes,success_rate\n{rows}")).unwrap();
            p
        };
        let sweeps = vec![
            (
                run("a", 10.0, 0.1),
                csv("a.csv", "0,50,45,0.9\n1.2,50,20,0.4\n"),
            ),
            (
                run("b", 10.0, 0.1),
                csv("b.csv", "0,50,35,0.7\n1.2,50,10,0.2\n"),
            ),
            (
                run("c", 0.0, 0.0),
                csv("c.csv", "0,50,25,0.5\n1.2,50,5,0.1\n"),
            ),
        ];
        let series = pooled_series(&sweeps).unwrap();
        assert_eq!(series.len(), 2);
        assert_eq!(series[0].points, vec![(0.0, 0.8), (1.2, 0.3)]);
        assert!(
            series[0]
                .label
                .contains("2 seeds pooled, 100 episodes per point")
        );
        assert_eq!(series[1].points, vec![(0.0, 0.5), (1.2, 0.1)]);
        // A seed swept at other sigmas cannot be pooled with its condition.
        let odd = (
            run("e", 10.0, 0.1),
            csv("e.csv", "0,50,45,0.9\n0.6,50,20,0.4\n"),
        );
        let Err(e) = pooled_series(&[sweeps[0].clone(), odd]) else {
            panic!("pooled across sigma grids")
        };
        let e = e.to_string();
        assert!(e.contains("e.csv") && e.contains("sigmas"), "{e}");
        // Another reward form is another condition, labelled so; runs that differ in a setting
        // the label does not name are refused, not pooled.
        let config = |name: &str, extra: &str| (run_with(name, 10.0, 0.1, extra), d.join("a.csv"));
        let rest = config("rest", r#", "shaping": "rest""#);
        let series = pooled_series(&[sweeps[0].clone(), rest.clone()]).unwrap();
        assert_eq!(series.len(), 2);
        assert!(
            series[1]
                .label
                .contains("w/ MEE, disturbance 0.1, rest shaping")
        );
        assert!(!series[0].label.contains("shaping"));
        let ours = config("ours", r#", "shaping": "ours""#);
        assert_eq!(run_label(&ours.0).unwrap(), "w/ MEE, disturbance 0.1");
        let other = config("lr", r#", "ppo": {"learning_rate": 0.001}"#);
        let Err(e) = pooled_series(&[sweeps[0].clone(), other.clone()]) else {
            panic!("pooled across learning rates")
        };
        let e = e.to_string();
        assert!(e.contains("lr") && e.contains("separate figures"), "{e}");
        let Err(e) = crate::workflow::curves::groups(&[sweeps[0].0.clone(), other.0]) else {
            panic!("curves pooled across learning rates")
        };
        assert!(e.to_string().contains("separate figures"), "{e}");
        let bad = config("bad", r#", "shaping": 3"#);
        let e = run_label(&bad.0).unwrap_err().to_string();
        assert!(e.contains("config.json") && e.contains("shaping"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
