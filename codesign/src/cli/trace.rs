//! `codesign trace`: one of an evaluation's episodes, action by action, as CSV
//! (`codesign::workflow::trace`), with how it ended.

use std::io::Write;
use std::path::PathBuf;

use firmware_sim::Fidelity;
use shared::task::TaskId;

use crate::io::write_atomically;
use crate::workflow::trace::{Trace, csv, run as trace};

/// What `trace` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct TraceArgs {
    /// Checkpoint of a `train` run (`<out>/checkpoint.bin`, `<out>/best.bin`), or the run's
    /// folder for the policy that stands for it.
    #[arg(long)]
    pub policy: PathBuf,
    /// The task the policy is for.
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// The episode's index in the evaluation (`evaluate --seed` with the same seed runs it as
    /// its episode of this index).
    #[arg(long, default_value_t = 0)]
    pub episode: u64,
    /// Seed of the evaluation's episodes.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Disturbance sigma (default: the one the policy trained with).
    #[arg(long, allow_negative_numbers = true)]
    pub sigma: Option<f64>,
    /// Pin the design (values in schema order, comma-separated); random per episode otherwise.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub morphology: Option<Vec<f64>>,
    /// Pin the shape (name or index); random per episode otherwise.
    #[arg(long)]
    pub shape: Option<String>,
    /// World fidelity: kinematic (training world), kinematic-fine or arm (the HIL world's
    /// robot, in-process).
    #[arg(long, value_enum, default_value_t = Fidelity::Kinematic)]
    pub fidelity: Fidelity,
    /// Sample the policy's actions from its Gaussian, as `evaluate --stochastic` does.
    #[arg(long)]
    pub stochastic: bool,
    /// Write the CSV to this file (atomically) and print only how the episode ended; without
    /// it the CSV goes to stdout and the ending to stderr.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// Runs `trace`: the CSV and how the episode ended.
pub fn run(a: TraceArgs, out: &mut impl Write) -> Result<(), String> {
    let t = trace(&Trace {
        policy: a.policy.clone(),
        task: a.task,
        episode: a.episode,
        seed: a.seed,
        sigma: a.sigma,
        morphology: a.morphology.clone(),
        shape: a.shape.clone(),
        fidelity: a.fidelity,
        sampling: crate::eval::Sampling::from_flag(a.stochastic),
    })?;
    let table = csv(a.task, a.fidelity, &t);
    let e = &t.end;
    let ending = format!(
        "{}: {} episode {} (seed {}, sigma {}, {} fidelity), design {:?}, shape {}: {} after {} \
         actions, return {:.2}, mean MEE {:.4} J",
        t.policy.display(),
        a.task,
        a.episode,
        a.seed,
        t.sigma,
        a.fidelity,
        t.morphology.values(),
        a.task.spec().shapes[t.shape.0 as usize].name,
        if e.success {
            "success"
        } else if e.ended_early {
            "failure, ended early"
        } else {
            "failure at the horizon"
        },
        e.actions,
        e.ret,
        e.mee,
    );
    // Writing to stdout or stderr can only fail when the reader went away: nothing to report.
    match &a.csv {
        Some(path) => {
            write_atomically(path, table.as_bytes()).map_err(|e| e.to_string())?;
            let _ = writeln!(out, "{ending}; {} written", path.display());
        }
        None => {
            let _ = out.write_all(table.as_bytes());
            eprintln!("{ending}");
        }
    }
    Ok(())
}
