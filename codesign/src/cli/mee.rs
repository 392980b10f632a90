//! `codesign mee`: one escape query, the fast formula beside the lattice solver and the
//! sampling planner, with the escape path as CSV and a picture.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;
use shared::task::{Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

use super::mee_solver::{MeeMethod, SolverArgs};
use crate::io::write_atomically;
use crate::mee::{Solution, from_state, solve_grid, solve_sampling};
use crate::plot::{EscapeScene, draw_escape};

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
    let shape = crate::inputs::shape(a.task, Some(&a.shape))?.unwrap_or(ShapeId(0));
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
        let scene = EscapeScene {
            tool_outlines: problem.tool_outlines(),
            start: problem.start,
            bounds: problem.bounds,
            turn_per_angle: problem.planar_turn(1.0),
        };
        draw_escape(&scene, &path, a.task, shape, file)?;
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
