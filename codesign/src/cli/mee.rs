//! `codesign mee` (one escape query: fast formula, lattice, sampling planner), `codesign
//! mee-validate` (fast vs reference over rollout states, with a scatter plot) and `codesign
//! bench-mee` (the U-cage problem of the BIT* comparison, error against time).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;
use shared::task::{Morphology, ShapeId, ShapeKind, TaskId};
use shared::wire::RobotState;

use crate::env::task::TaskEnvConfig;
use crate::eval::{FloatPolicy, Policy, RandomPolicy, scene_states};
use crate::io::write_atomically;
use crate::mee::{
    GridConfig, Problem, SamplingConfig, Solution, UCAGE_ANALYTIC, from_state, solve_grid,
    solve_sampling, u_cage_benchmark,
};
use crate::plot::{LinePlot, Series, both, draw_lines, range, register_font};
use crate::stats::{quantile, spearman};

/// Which solver a query uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MeeMethod {
    /// The lattice solver (exact on its lattice).
    Grid,
    /// The sampling planner (anytime roadmap).
    Sampling,
    /// `shared::mee`'s closed form only.
    Fast,
    /// All three.
    All,
}

/// The reference solvers' settings shared by the subcommands.
#[derive(Clone, Debug, clap::Args)]
pub struct SolverArgs {
    /// Lattice: cells along the longer side of the search box.
    #[arg(long, default_value_t = GridConfig::default().cells)]
    pub cells: usize,
    /// Lattice: angle steps per symmetry period of the object.
    #[arg(long, default_value_t = GridConfig::default().angles)]
    pub angles: usize,
    /// Sampling planner: free samples.
    #[arg(long, default_value_t = SamplingConfig::default().samples)]
    pub samples: usize,
    /// Sampling planner: seed of the samples.
    #[arg(long, default_value_t = 0)]
    pub planner_seed: u64,
}

impl SolverArgs {
    fn grid(&self) -> Result<GridConfig, String> {
        if !(4..=4000).contains(&self.cells) || !(1..=360).contains(&self.angles) {
            return Err("--cells must be in 4..=4000 and --angles in 1..=360".into());
        }
        // About 17 bytes per lattice node (clearance, cost, parent, closed).
        if self.cells * self.cells * self.angles > 20_000_000 {
            return Err(format!(
                "--cells {} with --angles {} is over 20 million lattice nodes (about 340 MB); lower one of them",
                self.cells, self.angles
            ));
        }
        Ok(GridConfig {
            cells: self.cells,
            angles: self.angles,
        })
    }
    fn sampling(&self) -> Result<SamplingConfig, String> {
        if !(10..=1_000_000).contains(&self.samples) {
            return Err("--samples must be in 10..=1000000".into());
        }
        Ok(SamplingConfig {
            samples: self.samples,
            seed: self.planner_seed,
            ..SamplingConfig::default()
        })
    }
}

/// What `mee` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct MeeArgs {
    /// The task (catch, vpush, panda-upush, scoop).
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// The design (values in schema order, comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub morphology: Vec<f64>,
    /// The object's shape: name or index.
    #[arg(long, default_value = "0")]
    pub shape: String,
    /// The object's pose x,y,yaw (planar tasks, world frame) or x,z,pitch (Scoop).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub object_pose: Vec<f64>,
    /// The tool's pose x,y,yaw (planar tasks) or x,z,pitch (Scoop's gripper frame).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0,0,0"
    )]
    pub tool_pose: Vec<f64>,
    /// Scoop: the gripper's opening (m) and the tips' flex (rad).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0.04,0"
    )]
    pub gripper: Vec<f64>,
    /// Solver.
    #[arg(long, value_enum, default_value = "all")]
    pub method: MeeMethod,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Write the escape path found (lattice, else planner) as CSV: u,v,angle in the tool frame.
    #[arg(long)]
    pub path_csv: Option<PathBuf>,
    /// Draw tool, object and escape path (SVG; a PNG beside it when a font is found).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn three(name: &str, v: &[f64]) -> Result<[f64; 3], String> {
    match v {
        [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok([*a, *b, *c]),
        _ => Err(format!("--{name} needs three finite numbers, got {v:?}")),
    }
}

/// The scene state of a query.
fn query_state(a: &MeeArgs) -> Result<RobotState, String> {
    let o = three("object-pose", &a.object_pose)?;
    let t = three("tool-pose", &a.tool_pose)?;
    let mut s = RobotState::ZERO;
    if a.task == TaskId::Scoop {
        let [opening, flex] = match a.gripper[..] {
            [w, f] if w.is_finite() && f.is_finite() && w > 0.0 => [w, f],
            _ => {
                return Err(format!(
                    "--gripper needs opening,flex (opening > 0), got {:?}",
                    a.gripper
                ));
            }
        };
        (s.object_pose[0], s.object_pose[2], s.object_pose[4]) = (o[0], o[1], o[2]);
        (s.tool_pose[0], s.tool_pose[2], s.tool_pose[4]) = (t[0], t[1], t[2]);
        s.joints[2] = opening;
        s.joints[3] = flex;
    } else {
        (s.object_pose[0], s.object_pose[1], s.object_pose[5]) = (o[0], o[1], o[2]);
        (s.tool_pose[0], s.tool_pose[1], s.tool_pose[5]) = (t[0], t[1], t[2]);
    }
    Ok(s)
}

/// One solver's answer with its time.
#[derive(Clone, Debug, Serialize)]
struct Timed {
    mee: Option<f64>,
    ms: f64,
    checks: usize,
    path_points: usize,
}

fn timed(f: impl FnOnce() -> Solution) -> (Solution, Timed) {
    let t = Instant::now();
    let s = f();
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let timed = Timed {
        mee: s.energy,
        ms,
        checks: s.checks,
        path_points: s.path.len(),
    };
    (s, timed)
}

/// Runs `mee`.
pub fn run(a: MeeArgs, out: &mut impl Write) -> Result<(), String> {
    let morphology =
        Morphology::new(a.task, &a.morphology).map_err(|e| format!("--morphology: {e}"))?;
    let shape = super::args::shape(a.task, Some(&a.shape))?.unwrap_or(ShapeId(0));
    let state = query_state(&a)?;
    let fast = shared::mee::min_escape_energy(&morphology, shape, &state);
    let problem = from_state(&morphology, shape, &state).map_err(|e| e.to_string())?;
    let (grid_cfg, sampling_cfg) = (a.solver.grid()?, a.solver.sampling()?);
    let want = |m: MeeMethod| a.method == m || a.method == MeeMethod::All;
    let grid = want(MeeMethod::Grid).then(|| timed(|| solve_grid(&problem, &grid_cfg)));
    let sampled =
        want(MeeMethod::Sampling).then(|| timed(|| solve_sampling(&problem, &sampling_cfg)));
    let path = grid
        .as_ref()
        .or(sampled.as_ref())
        .map(|(s, _)| s.path.clone())
        .unwrap_or_default();
    if let Some(file) = &a.path_csv {
        let mut csv = String::from("u,v,angle\n");
        for q in &path {
            csv.push_str(&format!("{},{},{}\n", q[0], q[1], q[2]));
        }
        write_atomically(file, csv.as_bytes()).map_err(|e| e.to_string())?;
    }
    if let Some(file) = &a.svg {
        draw_escape(&problem, &path, a.task, shape, file)?;
    }
    let line = |name: &str, t: &Timed| match t.mee {
        Some(e) => format!(
            "{name}: MEE {e:.6} J ({:.1} ms, {} clearance queries, path of {} poses)",
            t.ms, t.checks, t.path_points
        ),
        None => format!(
            "{name}: no escape found ({:.1} ms, {} clearance queries): caged completely in the search box, or the start overlaps the tool",
            t.ms, t.checks
        ),
    };
    if a.json {
        let j = serde_json::json!({
            "task": a.task.to_string(),
            "fast": fast,
            "grid": grid.as_ref().map(|g| &g.1),
            "sampling": sampled.as_ref().map(|s| &s.1),
            "tolerance": grid.as_ref().or(sampled.as_ref()).map(|s| s.0.tolerance),
        });
        writeln!(out, "{j}").map_err(|e| e.to_string())?;
    } else {
        writeln!(out, "fast (shared::mee): MEE {fast:.6} J").map_err(|e| e.to_string())?;
        if let Some((_, t)) = &grid {
            writeln!(out, "{}", line("grid", t)).map_err(|e| e.to_string())?;
        }
        if let Some((_, t)) = &sampled {
            writeln!(out, "{}", line("sampling", t)).map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// The object's outline at `q` in the (u, v) plane.
fn object_outline(kind: ShapeKind, q: [f64; 3]) -> Vec<(f64, f64)> {
    let (c, s) = (q[2].cos(), q[2].sin());
    let at = |p: [f64; 2]| (q[0] + c * p[0] - s * p[1], q[1] + s * p[0] + c * p[1]);
    let pts: Vec<[f64; 2]> = match kind {
        ShapeKind::Disk { radius } => (0..=48)
            .map(|k| {
                let a = k as f64 / 48.0 * std::f64::consts::TAU;
                [radius * a.cos(), radius * a.sin()]
            })
            .collect(),
        ShapeKind::Polygon { vertices } => vertices.iter().chain(&vertices[..1]).copied().collect(),
        ShapeKind::Cube { half } => vec![
            [-half, -half],
            [half, -half],
            [half, half],
            [-half, half],
            [-half, -half],
        ],
    };
    pts.into_iter().map(at).collect()
}

/// Draws tool, object at start (and at the path's end) and the escape path.
fn draw_escape(
    problem: &Problem,
    path: &[[f64; 3]],
    task: TaskId,
    shape: ShapeId,
    file: &Path,
) -> Result<(), String> {
    let kind = task.spec().shapes[shape.0 as usize].kind;
    let mut series: Vec<Series> = problem
        .tool_outlines()
        .into_iter()
        .enumerate()
        .map(|(k, o)| Series {
            label: if k == 0 { "tool".into() } else { String::new() },
            points: o.into_iter().map(|p| (p[0], p[1])).collect(),
            color: BLACK,
            line: true,
            markers: false,
        })
        .collect();
    series.push(Series {
        label: "object at the start".into(),
        points: object_outline(kind, problem.start),
        color: RGBColor(31, 119, 180),
        line: true,
        markers: false,
    });
    if let Some(end) = path.last() {
        series.push(Series {
            label: "escape path (object centre)".into(),
            points: path.iter().map(|q| (q[0], q[1])).collect(),
            color: RGBColor(214, 39, 40),
            line: true,
            markers: false,
        });
        series.push(Series {
            label: "object at the goal".into(),
            points: object_outline(kind, *end),
            color: RGBColor(255, 127, 14),
            line: true,
            markers: false,
        });
    }
    let [bu, bv] = problem.bounds;
    let unit = if task == TaskId::Catch { "units" } else { "m" };
    let (u_name, v_name) = if task == TaskId::Scoop {
        ("x across the gripper", "z")
    } else {
        ("x (tool frame)", "y (tool frame)")
    };
    let plot = LinePlot {
        title: format!("{task}: escape path"),
        x_label: format!("{u_name}, {unit}"),
        y_label: format!("{v_name}, {unit}"),
        x: (bu[0], bu[1]),
        y: (bv[0], bv[1]),
        series,
    };
    let png = register_font().is_ok();
    let stem = file.with_extension("");
    both(
        &stem,
        png,
        |root| draw_lines(root, &plot),
        |root| draw_lines(root, &plot),
    )
}

/// What `mee-validate` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct ValidateArgs {
    /// The task (catch, vpush, panda-upush, scoop).
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// States to compare.
    #[arg(long, default_value_t = 200)]
    pub states: usize,
    /// Seed of the rollouts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Roll out this trained policy (a `train` checkpoint); uniform random actions otherwise.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Take a state every this many policy actions.
    #[arg(long, default_value_t = 10)]
    pub stride: usize,
    /// Reference solver.
    #[arg(long, value_enum, default_value = "grid")]
    pub method: MeeMethod,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Folder for states.csv (per state: design, shape, the tool's joints, the object in the
    /// tool frame, contact tolerance, fast and reference MEE), summary.json and
    /// scatter.{svg,png}.
    #[arg(long)]
    pub out: PathBuf,
}

/// The comparison's statistics.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Validation {
    /// States compared (the reference found an escape or a complete cage for each).
    pub states: usize,
    /// States the reference could not set up or solve (the start overlapped the tool).
    pub skipped: usize,
    /// |fast - reference|, J: mean, p95, max.
    pub abs_mean: f64,
    /// p95 of the absolute error, J.
    pub abs_p95: f64,
    /// Largest absolute error, J.
    pub abs_max: f64,
    /// |fast - reference| / reference over states with reference > 0: mean, p95, max.
    pub rel_mean: f64,
    /// p95 of the relative error.
    pub rel_p95: f64,
    /// Largest relative error.
    pub rel_max: f64,
    /// Spearman rank correlation of fast and reference.
    pub spearman: f64,
    /// Share of states the fast formula calls caged (> 0) that the reference calls free (0).
    pub false_caged: f64,
    /// Share of states the fast formula calls free that the reference calls caged.
    pub false_free: f64,
    /// Share of states where the two differ by more than 10 % of the reference (or the fast
    /// formula is positive on a free state).
    pub off_by_10_percent: f64,
    /// Time per reference query, ms: wall time x worker threads / queries.
    pub ms_per_query: f64,
}

/// The statistics of pairs `(fast, reference)`.
pub fn compare(pairs: &[(f64, f64)], skipped: usize, ms_per_query: f64) -> Validation {
    let n = pairs.len().max(1) as f64;
    let mut abs: Vec<f64> = pairs.iter().map(|(f, r)| (f - r).abs()).collect();
    abs.sort_by(f64::total_cmp);
    let mut rel: Vec<f64> = pairs
        .iter()
        .filter(|(_, r)| *r > 0.0)
        .map(|(f, r)| (f - r).abs() / r)
        .collect();
    rel.sort_by(f64::total_cmp);
    let share =
        |pred: &dyn Fn(&(f64, f64)) -> bool| pairs.iter().filter(|p| pred(p)).count() as f64 / n;
    let (fast, reference): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    Validation {
        states: pairs.len(),
        skipped,
        abs_mean: abs.iter().sum::<f64>() / n,
        abs_p95: quantile(&abs, 0.95),
        abs_max: abs.last().copied().unwrap_or(0.0),
        rel_mean: rel.iter().sum::<f64>() / rel.len().max(1) as f64,
        rel_p95: quantile(&rel, 0.95),
        rel_max: rel.last().copied().unwrap_or(0.0),
        spearman: spearman(&fast, &reference),
        false_caged: share(&|(f, r)| *f > 0.0 && *r == 0.0),
        false_free: share(&|(f, r)| *f == 0.0 && *r > 0.0),
        off_by_10_percent: share(&|(f, r)| {
            if *r > 0.0 {
                (f - r).abs() > 0.1 * r
            } else {
                *f > 0.0
            }
        }),
        ms_per_query,
    }
}

/// Runs `mee-validate`.
pub fn validate(a: ValidateArgs, out: &mut impl Write) -> Result<Validation, String> {
    if a.states == 0 || a.states > 1_000_000 {
        return Err("--states must be in 1..=1000000".into());
    }
    if a.method == MeeMethod::Fast || a.method == MeeMethod::All {
        return Err("--method must be grid or sampling (the reference to compare with)".into());
    }
    let (grid_cfg, sampling_cfg) = (a.solver.grid()?, a.solver.sampling()?);
    let cfg = TaskEnvConfig::new(a.task);
    let checkpoint;
    let random = RandomPolicy {
        actions: a.task.spec().actions.len(),
        seed: a.seed,
    };
    let policy: &dyn Policy = match &a.policy {
        Some(path) => {
            checkpoint = super::train::load_checkpoint(path)?;
            let task = checkpoint.task().map_err(|e| e.to_string())?;
            if task != a.task {
                return Err(format!(
                    "{}: the policy is for {task}, not {}",
                    path.display(),
                    a.task
                ));
            }
            &FloatPolicy {
                agent: &checkpoint.state.agent,
                obs_stats: &checkpoint.state.obs_stats,
            }
        }
        None => &random,
    };
    let states = scene_states(policy, &cfg, a.states, a.stride, a.seed);
    let bar = super::progress(states.len() as u64, "reference MEE queries");
    let started = Instant::now();
    // Per state: the object's start in the tool frame and the contact tolerance used, and
    // (fast, reference) when solved.
    type Compared = (Option<([f64; 3], f64)>, Option<(f64, f64)>);
    let results: Vec<Compared> = states
        .par_iter()
        .map(|(m, shape, s)| {
            let fast = shared::mee::min_escape_energy(m, *shape, s);
            let problem = from_state(m, *shape, s).ok();
            let solution = problem.as_ref().map(|p| match a.method {
                MeeMethod::Sampling => solve_sampling(p, &sampling_cfg),
                _ => solve_grid(p, &grid_cfg),
            });
            bar.inc(1);
            let start = problem
                .zip(solution.as_ref())
                .map(|(p, s)| (p.start, s.tolerance));
            let reference = solution.and_then(|s| s.energy);
            (start, reference.map(|r| (fast, r)))
        })
        .collect();
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let threads = rayon::current_num_threads() as f64;
    let pairs: Vec<(f64, f64)> = results.iter().filter_map(|r| r.1).collect();
    let skipped = results.len() - pairs.len();
    let v = compare(
        &pairs,
        skipped,
        elapsed * 1e3 * threads / results.len().max(1) as f64,
    );
    std::fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let mut csv =
        String::from("state,design,shape,joints,u,v,angle,tolerance,fast_j,reference_j\n");
    let joints = a.task.spec().joints.len();
    for (k, ((m, shape, s), (start, r))) in states.iter().zip(&results).enumerate() {
        let design: Vec<String> = m.values().iter().map(|v| format!("{v}")).collect();
        let joints: Vec<String> = s.joints[..joints].iter().map(|v| format!("{v}")).collect();
        let q = start.map_or([const { String::new() }; 4], |(q, tol)| {
            [q[0], q[1], q[2], tol].map(|x| format!("{x}"))
        });
        let (f, r) = match r {
            Some((f, r)) => (format!("{f}"), format!("{r}")),
            None => (String::new(), String::new()),
        };
        csv.push_str(&format!(
            "{k},{},{},{},{},{f},{r}\n",
            design.join(" "),
            shape.0,
            joints.join(" "),
            q.join(",")
        ));
    }
    write_atomically(&a.out.join("states.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;
    let summary = serde_json::json!({"task": a.task.to_string(), "method": format!("{:?}", a.method).to_lowercase(),
        "seed": a.seed, "policy": a.policy, "validation": &v});
    write_atomically(
        &a.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)
            .map_err(|e| e.to_string())?
            .as_bytes(),
    )
    .map_err(|e| e.to_string())?;
    scatter(&pairs, a.task, &a.out.join("scatter"))?;
    writeln!(
        out,
        "{}: {} states ({} skipped); |fast - reference| mean {:.3e} J, p95 {:.3e} J, max {:.3e} J; relative mean {:.1} %, p95 {:.1} %, max {:.1} %; Spearman {:.3}; false caged {:.1} %, false free {:.1} %; off by > 10 %: {:.1} % of states; {:.1} ms per reference query; wrote {}",
        a.task,
        v.states,
        v.skipped,
        v.abs_mean,
        v.abs_p95,
        v.abs_max,
        100.0 * v.rel_mean,
        100.0 * v.rel_p95,
        100.0 * v.rel_max,
        v.spearman,
        100.0 * v.false_caged,
        100.0 * v.false_free,
        100.0 * v.off_by_10_percent,
        v.ms_per_query,
        a.out.display()
    )
    .map_err(|e| e.to_string())?;
    Ok(v)
}

/// Fast against reference, with the diagonal.
fn scatter(pairs: &[(f64, f64)], task: TaskId, stem: &Path) -> Result<(), String> {
    let hi = range(pairs.iter().flat_map(|(f, r)| [*f, *r]), Some(0.0)).1;
    let plot = LinePlot {
        title: format!("{task}: fast MEE against the reference"),
        x_label: "reference MEE (escape-path search), J".into(),
        y_label: "fast MEE (shared::mee), J".into(),
        x: (0.0, hi * 1.05),
        y: (0.0, hi * 1.05),
        series: vec![
            Series {
                label: "fast = reference".into(),
                points: vec![(0.0, 0.0), (hi, hi)],
                color: RGBColor(150, 150, 150),
                line: true,
                markers: false,
            },
            Series {
                label: "rollout states".into(),
                points: pairs.iter().map(|(f, r)| (*r, *f)).collect(),
                color: RGBColor(31, 119, 180),
                line: false,
                markers: true,
            },
        ],
    };
    let png = register_font().is_ok();
    both(
        stem,
        png,
        |root| draw_lines(root, &plot),
        |root| draw_lines(root, &plot),
    )
}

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
