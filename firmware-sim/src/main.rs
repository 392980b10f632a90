//! `firmware-sim`: the simulated robot's command line. Built so far: `bench`, raw scene stepping.

use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use firmware_sim::{Scene, SceneConfig};
use shared::task::{Morphology, ShapeId, TaskId};

/// The simulated Franka Panda, U tool and scoop gripper of CageCoOpt, and the training worlds.
#[derive(Debug, Parser)]
#[command(name = "firmware-sim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Measure raw scene stepping on one core: simulated seconds per wall-clock second.
    Bench {
        /// Tasks to measure (catch, vpush); all built ones by default.
        #[arg(long, value_parser = parse_task)]
        task: Vec<TaskId>,
        /// Simulated seconds per run.
        #[arg(long, default_value_t = 60.0)]
        sim_seconds: f64,
        /// Runs per task; the median is reported.
        #[arg(long, default_value_t = 3)]
        repeats: u32,
    },
}

fn parse_task(s: &str) -> Result<TaskId, String> {
    s.parse::<TaskId>().map_err(|e| e.to_string())
}

/// The authors' Python environments measured on this kind of machine (issue text): env steps
/// per second times their step length.
fn reference_sim_rate(task: TaskId) -> f64 {
    match task {
        TaskId::Catch => 70.0,
        TaskId::VPush => 67.0,
        TaskId::PandaUPush => 12.0,
        TaskId::Scoop => 57.0,
    }
}

fn bench(tasks: Vec<TaskId>, sim_seconds: f64, repeats: u32) -> Result<(), String> {
    if !(sim_seconds.is_finite() && sim_seconds > 0.0) {
        return Err(format!(
            "--sim-seconds {sim_seconds} must be a positive number"
        ));
    }
    if repeats == 0 {
        return Err("--repeats must be at least 1".into());
    }
    let tasks = if tasks.is_empty() {
        vec![TaskId::Catch, TaskId::VPush]
    } else {
        tasks
    };
    println!("task      fidelity   sim-s/wall-s (median of {repeats})   authors' Python   ratio");
    for task in tasks {
        let mut rates = Vec::new();
        for r in 0..repeats {
            let config = SceneConfig::new(Morphology::midpoint(task), ShapeId(0), r as u64);
            let mut scene = Scene::new(config).map_err(|e| e.to_string())?;
            let steps = (sim_seconds / scene.dt()).ceil() as u64;
            let start = Instant::now();
            for k in 0..steps {
                // A moving tool, so contacts and the solver are exercised, not a resting world.
                let t = k as f64 * scene.dt();
                let a = task.spec().actions;
                let cmd: Vec<f64> = a
                    .iter()
                    .enumerate()
                    .map(|(i, s)| s.scale * (t * (1.0 + i as f64)).sin())
                    .collect();
                scene.set_command(&cmd);
                scene.step();
            }
            rates.push(steps as f64 * scene.dt() / start.elapsed().as_secs_f64());
        }
        rates.sort_by(f64::total_cmp);
        let median = rates[rates.len() / 2];
        let reference = reference_sim_rate(task);
        println!(
            "{:<9} kinematic  {:>12.0}                       {:>8.0}      {:>6.1}x",
            task.name(),
            median,
            reference,
            median / reference
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Bench {
            task,
            sim_seconds,
            repeats,
        } => bench(task, sim_seconds, repeats),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
