//! `firmware-sim`: the simulated robot's command line: `serve` a scene over iceoryx2, or `bench`
//! raw scene stepping.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand, ValueEnum};
use firmware_sim::serve::{self, Faults, Mode, ServeConfig};
use firmware_sim::{Fidelity, Scene, SceneConfig};
use shared::task::{Morphology, ShapeId, TaskId};

/// The simulated Franka Panda, U tool and scoop gripper of CageCoOpt, and the training worlds.
#[derive(Debug, Parser)]
#[command(name = "firmware-sim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModeArg {
    /// A cycle ends when the command answering its state arrives (deterministic).
    Lockstep,
    /// A cycle every 1 ms of wall-clock time.
    Free,
}

#[derive(Debug, clap::Args)]
struct SceneArgs {
    /// The task (catch, vpush, panda-upush, scoop).
    #[arg(long, value_parser = str::parse::<TaskId>)]
    task: TaskId,
    /// Morphology values in schema order, comma-separated (`codesign tasks` lists them);
    /// the middle of every bound by default.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    morphology: Option<Vec<f64>>,
    /// Object shape: name or index (`codesign tasks` lists them).
    #[arg(long, default_value = "0")]
    shape: String,
    /// Seed of the scene's initial conditions and disturbances.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Disturbance sigma; the task's training value by default.
    #[arg(long, allow_negative_numbers = true)]
    sigma: Option<f64>,
    /// Tool fidelity.
    #[arg(long, value_enum, default_value_t = Fidelity::Arm)]
    fidelity: Fidelity,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Serve a scene over iceoryx2 as the robot: a state per 1 ms cycle, commands applied.
    Serve {
        #[command(flatten)]
        scene: SceneArgs,
        /// iceoryx2 service name prefix (states on `<name>/robot_state`, commands on
        /// `<name>/command`).
        #[arg(long, default_value = shared::wire::service::DEFAULT_NAME)]
        service: String,
        /// Pacing.
        #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
        mode: ModeArg,
        /// Stop after this many cycles (default: run until interrupted).
        #[arg(long)]
        cycles: Option<u64>,
        /// Lock-step: wall-clock ms to wait for a cycle's command before counting it missing.
        #[arg(long, default_value_t = 1000)]
        cycle_timeout_ms: u64,
        /// Fault injection: probability that a state is dropped.
        #[arg(long, default_value_t = 0.0)]
        drop: f64,
        /// Fault injection: probability that a state is delayed (published out of order).
        #[arg(long, default_value_t = 0.0)]
        delay: f64,
        /// Fault injection: how many cycles a delayed state is late.
        #[arg(long, default_value_t = 5)]
        delay_cycles: u32,
        /// Fault injection: sigma of sensor noise on the object's x, y (m) and yaw (rad).
        #[arg(long, default_value_t = 0.0)]
        noise: f64,
        /// Fault injection: freeze (no state, no step) at this cycle ...
        #[arg(long)]
        freeze_at: Option<u64>,
        /// ... for this many ms.
        #[arg(long, default_value_t = 100)]
        freeze_ms: u64,
        /// Fault injection: abort the process at this cycle, as a crash (no cleanup).
        #[arg(long)]
        abort_at: Option<u64>,
        /// Fault injection: from this cycle on, publish states whose object pose is NaN.
        #[arg(long)]
        nan_at: Option<u64>,
        /// Fault injection: for this many cycles.
        #[arg(long, default_value_t = 1)]
        nan_cycles: u64,
        /// Seed of the fault injection.
        #[arg(long, default_value_t = 0)]
        fault_seed: u64,
        /// Write the last state and the run's counters to this JSON file (atomically).
        #[arg(long)]
        final_state: Option<PathBuf>,
    },
    /// Publish a scene's object pose and goal as perception (`<name>/perception`), for
    /// `runtime run --robot fci:HOST`: a stand-in for motion capture. The object stays where the
    /// scene's reset puts it (nothing here moves it).
    Perceive {
        #[command(flatten)]
        scene: SceneArgs,
        /// iceoryx2 service name prefix.
        #[arg(long, default_value = shared::wire::service::DEFAULT_NAME)]
        service: String,
        /// Samples per second.
        #[arg(long, default_value_t = 1000.0)]
        rate_hz: f64,
        /// Stop after this many seconds (default: until interrupted).
        #[arg(long)]
        seconds: Option<f64>,
    },
    /// Write the FR3 as a MuJoCo model (MJCF) for an FCI simulator (franka-sim's `$FR3_MJCF`):
    /// the DH chain, the FR3's joint limits and Franka's published link inertias.
    Fr3Model {
        /// Where to write it (atomically).
        #[arg(long)]
        out: PathBuf,
    },
    /// Measure raw scene stepping on one core: simulated seconds per wall-clock second.
    Bench {
        /// Tasks to measure (catch, vpush, panda-upush, scoop); all by default.
        #[arg(long, value_parser = str::parse::<TaskId>)]
        task: Vec<TaskId>,
        /// Simulated seconds per run.
        #[arg(long, default_value_t = 60.0)]
        sim_seconds: f64,
        /// Runs per task; the median is reported.
        #[arg(long, default_value_t = 3)]
        repeats: u32,
    },
}

fn probability(name: &str, p: f64) -> Result<f64, String> {
    if (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err(format!("--{name} {p} must be a probability in [0, 1]"))
    }
}

impl SceneArgs {
    fn config(&self) -> Result<SceneConfig, String> {
        let spec = self.task.spec();
        let morphology = match &self.morphology {
            None => Morphology::midpoint(self.task),
            Some(v) => Morphology::new(self.task, v).map_err(|e| format!("--morphology: {e}"))?,
        };
        let shape = match spec.parse_shape(&self.shape) {
            Some(s) => s,
            None => {
                return Err({
                    let names: Vec<&str> = spec.shapes.iter().map(|s| s.name).collect();
                    format!(
                        "--shape '{}' is not a shape of {} (names: {}; or an index below {})",
                        self.shape,
                        self.task,
                        names.join(", "),
                        names.len()
                    )
                });
            }
        };
        let mut config = SceneConfig::new(morphology, shape, self.seed);
        if let Some(sigma) = self.sigma {
            if !(sigma.is_finite() && sigma >= 0.0) {
                return Err(format!("--sigma {sigma} must be a finite number >= 0"));
            }
            config = config.sigma(sigma);
        }
        config.fidelity = self.fidelity;
        Ok(config)
    }
}

fn state_json(summary: &serve::ServeSummary) -> String {
    let s = summary.last_state.unwrap_or(shared::wire::RobotState::ZERO);
    serde_json::json!({
        "cycles": summary.cycles,
        "commands": summary.commands,
        "missed": summary.missed,
        "reflex_stops": summary.reflex_stops,
        "wrong_task": summary.wrong_task,
        "clipped": summary.clipped,
        "dropped": summary.dropped,
        "delayed": summary.delayed,
        "nan_states": summary.nan_states,
        "overruns": summary.overruns,
        "ramp_cycles": summary.ramp_cycles,
        "end": summary.end.name(),
        "last_state": {
            "seq": s.seq, "stamp_ns": s.stamp_ns, "flags": s.flags,
            "tool_pose": s.tool_pose, "tool_twist": s.tool_twist,
            "object_pose": s.object_pose, "object_twist": s.object_twist,
            "goal": s.goal, "joints": s.joints, "joint_velocities": s.joint_velocities,
        },
    })
    .to_string()
}

fn run_serve(cmd: Command) -> Result<(), String> {
    let Command::Serve {
        scene,
        service,
        mode,
        cycles,
        cycle_timeout_ms,
        drop,
        delay,
        delay_cycles,
        noise,
        freeze_at,
        freeze_ms,
        abort_at,
        nan_at,
        nan_cycles,
        fault_seed,
        final_state,
    } = cmd
    else {
        unreachable!("called for serve only");
    };
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(format!("--noise {noise} must be a finite number >= 0"));
    }
    let (drop, delay) = (probability("drop", drop)?, probability("delay", delay)?);
    if drop + delay > 1.0 {
        return Err("--drop plus --delay must not exceed 1".into());
    }
    let config = ServeConfig {
        scene: scene.config()?,
        service,
        mode: match mode {
            ModeArg::Lockstep => Mode::LockStep,
            ModeArg::Free => Mode::FreeRun,
        },
        cycles,
        cycle_timeout: Duration::from_millis(cycle_timeout_ms),
        faults: Faults {
            seed: fault_seed,
            drop,
            delay,
            delay_cycles,
            noise,
            freeze_at,
            freeze_ms,
            abort_at,
            nan_at,
            nan_cycles,
        },
    };
    let summary = serve::serve(&config).map_err(|e| e.to_string())?;
    eprintln!(
        "firmware-sim: {} cycles, {} commands, {} missed, {} reflex stops, {} clipped, {} wrong-task commands, {} dropped, {} delayed, {} overruns; ended by {}{}",
        summary.cycles,
        summary.commands,
        summary.missed,
        summary.reflex_stops,
        summary.clipped,
        summary.wrong_task,
        summary.dropped,
        summary.delayed,
        summary.overruns,
        summary.end.name(),
        if summary.ramp_cycles > 0 {
            format!(
                " after the runtime's ramp to rest of {} cycles ({} ms)",
                summary.ramp_cycles, summary.ramp_cycles
            )
        } else {
            String::new()
        }
    );
    if let Some(path) = final_state {
        firmware_sim::files::write_atomically(&path, state_json(&summary).as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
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
        TaskId::ALL.to_vec()
    } else {
        tasks
    };
    println!(
        "task         fidelity   sim-s/wall-s (median of {repeats})   authors' Python   ratio"
    );
    for (task, fidelity) in tasks
        .into_iter()
        .flat_map(|t| [(t, Fidelity::Kinematic), (t, Fidelity::Arm)])
    {
        let actions = task.spec().actions;
        let mut rates = Vec::new();
        for r in 0..repeats {
            let mut config = SceneConfig::new(Morphology::midpoint(task), ShapeId(0), r as u64);
            config.fidelity = fidelity;
            let mut scene = Scene::new(config).map_err(|e| e.to_string())?;
            let steps = (sim_seconds / scene.dt()).ceil() as u64;
            let mut cmd = [0.0; shared::task::MAX_ACTION];
            let start = Instant::now();
            for k in 0..steps {
                // A moving tool, so contacts and the solver are exercised, not a resting world.
                let t = k as f64 * scene.dt();
                for (i, (c, s)) in cmd.iter_mut().zip(actions).enumerate() {
                    *c = s.scale * (t * (1.0 + i as f64)).sin();
                }
                scene.set_command(&cmd);
                scene.step();
            }
            rates.push(steps as f64 * scene.dt() / start.elapsed().as_secs_f64());
        }
        rates.sort_by(f64::total_cmp);
        let median = rates[rates.len() / 2];
        let reference = reference_sim_rate(task);
        println!(
            "{:<12} {:<10} {:>12.0}                       {:>8.0}      {:>6.1}x",
            task.name(),
            format!("{fidelity:?}").to_lowercase(),
            median,
            reference,
            median / reference
        );
    }
    Ok(())
}

fn run_perceive(
    scene: &SceneArgs,
    service: String,
    rate_hz: f64,
    seconds: Option<f64>,
) -> Result<(), String> {
    let duration = match seconds {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
        Some(s) => return Err(format!("--seconds {s} must be a positive number")),
    };
    let config = firmware_sim::perceive::PerceiveConfig {
        scene: scene.config()?,
        service,
        rate_hz,
        duration,
    };
    let published = firmware_sim::perceive::perceive(&config)?;
    eprintln!("firmware-sim perceive: {published} samples published");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        cmd @ Command::Serve { .. } => run_serve(cmd),
        Command::Bench {
            task,
            sim_seconds,
            repeats,
        } => bench(task, sim_seconds, repeats),
        Command::Perceive {
            scene,
            service,
            rate_hz,
            seconds,
        } => run_perceive(&scene, service, rate_hz, seconds),
        Command::Fr3Model { out } => {
            firmware_sim::files::write_atomically(&out, firmware_sim::arm::mjcf::fr3().as_bytes())
                .map_err(|e| format!("{}: {e}", out.display()))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
