//! `runtime`: runs a policy blob at 1 kHz against a robot over iceoryx2 or a Franka's FCI.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};
use runtime::{Pacing, RunConfig, RunEnd, RunSummary};
use shared::blob::{MAX_BLOB_LEN, decode};
use shared::control::ControllerConfig;

/// Counts heap allocations made by a thread while its `COUNTING` is set: the loop's (or the FCI
/// callback's), after setup. Other threads (telemetry's) allocate uncounted.
struct Counting;
thread_local! {
    // `const` and without a destructor: reading it never allocates.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

/// Counts (`true`) or stops counting (`false`) the calling thread's allocations.
fn count_allocations(on: bool) {
    COUNTING.with(|c| c.set(on));
}

fn counting() -> bool {
    COUNTING.with(Cell::get)
}

// SAFETY: defers to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract is System's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The 1 kHz CageCoOpt runtime.
#[derive(Debug, Parser)]
#[command(name = "runtime", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModeArg {
    /// One cycle per new robot state (with `firmware-sim serve --mode lockstep`).
    Lockstep,
    /// One cycle per 1 ms of wall-clock time.
    Free,
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    /// The policy blob (`codesign export`).
    #[arg(long)]
    blob: PathBuf,
    /// Pacing.
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    mode: ModeArg,
    /// iceoryx2 service prefix of the robot (with `--robot fci:HOST`: of the run's telemetry).
    #[arg(long, default_value = shared::wire::service::DEFAULT_NAME)]
    service: String,
    /// The object's shape: name or index in the blob task's set.
    #[arg(long, default_value = "0")]
    shape: String,
    /// Stop after this many cycles (default: until interrupted). Lock-step counts robot cycles
    /// from the first state seen (stale turns of the loop do not count); free-run, loop turns.
    #[arg(long)]
    cycles: Option<u64>,
    /// Resume after a safe stop when fresh, sane states return.
    #[arg(long)]
    resume_after_stop: bool,
    /// Lock-step: ms to wait for a new state before the cycle counts as stale.
    #[arg(long, default_value_t = 100)]
    state_timeout_ms: u64,
    /// Lock-step: end the run after this many stale cycles in a row (the robot is gone).
    #[arg(long, default_value_t = 200)]
    give_up_after: u64,
    /// Seconds to wait for the robot's first state.
    #[arg(long, default_value_t = 30.0)]
    connect_timeout: f64,
    /// Pin the loop to this CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Run the loop under SCHED_FIFO at this priority (1-99).
    #[arg(long)]
    fifo: Option<i32>,
    /// Lock all memory (mlockall).
    #[arg(long)]
    mlock: bool,
    /// Write the summary as JSON to this file (atomically).
    #[arg(long)]
    summary_json: Option<PathBuf>,
    /// The robot: `iceoryx2` (the simulator's protocol, on `--service`) or `fci:HOST[:PORT]`, a
    /// Franka's own interface (Panda-UPush blobs; the object's pose from `--perception`).
    #[arg(long, default_value = "iceoryx2")]
    robot: String,
    /// FCI: the arm you expect (`panda` or `fr3`); the run refuses a robot that reports the
    /// other. By default the arm the robot reports.
    #[arg(long)]
    arm: Option<String>,
    /// FCI: connect, read and print the robot's state, move nothing.
    #[arg(long)]
    dry_run: bool,
    /// FCI: iceoryx2 service prefix of perception (`<name>/perception`).
    #[arg(long, default_value = shared::wire::service::DEFAULT_NAME)]
    perception: String,
    /// FCI: perception older than this many ms of robot time hides the object (safe stop).
    #[arg(long, default_value_t = 50)]
    perception_max_age_ms: u64,
    /// FCI: the flange's start position `X,Y` (m, robot base frame), reached before the episode
    /// at the task's height and yaw; the middle of the task's reset range by default.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    start: Option<Vec<f64>>,
    /// FCI: `enforce` real-time scheduling as libfranka does (a PREEMPT_RT kernel), or `ignore`
    /// it (a simulator on an ordinary kernel).
    #[arg(long, value_enum, default_value_t = RealtimeArg::Enforce)]
    realtime: RealtimeArg,
    /// FCI fault injection for tests: `CYCLE:JOINT:RAD_S` adds RAD_S to joint JOINT's (1-7)
    /// command from episode cycle CYCLE on, a jump the robot must refuse.
    #[arg(long)]
    fault_velocity_step: Option<String>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum RealtimeArg {
    /// Refuse to run without real-time scheduling.
    Enforce,
    /// Run without (simulators, ordinary kernels).
    Ignore,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a blob against a robot and print a summary at exit.
    Run(RunArgs),
    /// Print the telemetry of a running `runtime run`, one line per message (every 100
    /// cycles): mode, events, MEE, stale cycles, safe stops, command success rate, compute
    /// percentiles.
    Monitor {
        /// iceoryx2 service prefix of the robot the runtime drives.
        #[arg(long, default_value = shared::wire::service::DEFAULT_NAME)]
        service: String,
        /// Stop after this many messages (default: until interrupted).
        #[arg(long)]
        count: Option<u64>,
        /// Give up, with an error, after this many seconds without a message.
        #[arg(long, default_value_t = 30.0)]
        timeout: f64,
        /// One JSON object per line instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Time the kernel of one cycle in a tight loop, without I/O: int8 inference, the fast MEE
    /// and a whole `Controller::step` (percentiles over `--iterations` calls each).
    KernelBench {
        /// The policy blob.
        #[arg(long)]
        blob: PathBuf,
        /// Calls per measured function.
        #[arg(long, default_value_t = 100_000)]
        iterations: u64,
        /// The object's shape: name or index in the blob task's set.
        #[arg(long, default_value = "0")]
        shape: String,
    },
    /// Free-run HIL benchmark: `run --mode free` for `--seconds`, then the same summary.
    Bench {
        #[command(flatten)]
        run: RunArgs,
        /// Wall-clock seconds.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
    },
}

fn summary_text(s: &RunSummary, allocations: u64) -> String {
    let us = |ns: u64| ns as f64 / 1000.0;
    format!(
        "runtime: {} cycles ({} robot cycles); compute p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us; period error p50 {:.1} us, p99 {:.1} us, max {:.1} us; command success rate {:.3}; {} safe stops, {} stale cycles, {} cage breaks, {} objects lost; {} allocations in the loop{}",
        s.cycles,
        s.robot_cycles,
        us(s.compute.quantile(0.5)),
        us(s.compute.quantile(0.99)),
        us(s.compute.quantile(0.999)),
        us(s.compute.max()),
        us(s.period_error.quantile(0.5)),
        us(s.period_error.quantile(0.99)),
        us(s.period_error.max()),
        s.command_success_rate,
        s.safe_stops,
        s.stale,
        s.cage_breaks,
        s.objects_lost,
        allocations,
        end_text(s)
    ) + &outcome_text(s)
}

/// The episode's outcome by the task's rules, as the summary says it.
fn outcome_text(s: &RunSummary) -> String {
    let o = &s.outcome;
    if o.judged == 0 {
        return String::new();
    }
    let mut t = format!(
        "; episode by the task's rule: {}",
        if o.success { "success" } else { "no success" }
    );
    if let Some(at) = o.success_at {
        t += &format!(" (first held at robot cycle {at}");
        t += if o.success { ")" } else { ", not at the end)" };
    }
    if let Some(at) = o.ended_at {
        t += &format!("; the rules would have ended it at robot cycle {at}");
    }
    t
}

/// How the run ended, as the summary's last clause says it.
fn end_text(s: &RunSummary) -> String {
    let ramp = |why: &str| {
        format!(
            "; ended on {why}: motion brought to rest in {} cycles ({} ms), EPISODE_DONE sent",
            s.ramp_cycles, s.ramp_cycles
        )
    };
    match s.end {
        RunEnd::Cycles => ramp("--cycles"),
        RunEnd::Signal => ramp("a signal"),
        RunEnd::SecondSignal => format!(
            "; ended on a second signal {} cycles into the ramp to rest: the robot's reflex stops it",
            s.ramp_cycles
        ),
        RunEnd::RobotEnded => "; ended: the robot ended the session (it braked)".into(),
        RunEnd::RobotLost => "; ended: the robot stopped answering".into(),
        RunEnd::Running => String::new(),
    }
}

fn summary_json(s: &RunSummary, allocations: u64) -> String {
    let last = s.last_state.unwrap_or(shared::wire::RobotState::ZERO);
    serde_json::json!({
        "cycles": s.cycles,
        "robot_cycles": s.robot_cycles,
        "compute_ns": {"p50": s.compute.quantile(0.5), "p99": s.compute.quantile(0.99),
                       "p999": s.compute.quantile(0.999), "max": s.compute.max()},
        "period_error_ns": {"p50": s.period_error.quantile(0.5), "p99": s.period_error.quantile(0.99),
                            "max": s.period_error.max()},
        "command_success_rate": s.command_success_rate,
        "safe_stops": s.safe_stops,
        "stale_cycles": s.stale,
        "cage_breaks": s.cage_breaks,
        "objects_lost": s.objects_lost,
        "allocations_in_loop": allocations,
        "robot_lost": s.end == RunEnd::RobotLost,
        "end": s.end.name(),
        "ramp_cycles": s.ramp_cycles,
        "outcome": {"success": s.outcome.success, "success_at": s.outcome.success_at,
                    "ended_at": s.outcome.ended_at, "judged": s.outcome.judged},
        "last_state": {"seq": last.seq, "flags": last.flags, "tool_pose": last.tool_pose,
                       "object_pose": last.object_pose, "joints": last.joints},
    })
    .to_string()
}

/// The bytes of `--blob`.
fn read_blob(args: &RunArgs) -> Result<Vec<u8>, String> {
    let bytes = std::fs::read(&args.blob).map_err(|e| format!("{}: {e}", args.blob.display()))?;
    if bytes.len() > MAX_BLOB_LEN {
        return Err(format!(
            "{}: {} bytes is larger than any policy blob",
            args.blob.display(),
            bytes.len()
        ));
    }
    Ok(bytes)
}

/// The blob in `bytes` and the shape of a run, validated.
fn load<'b>(
    bytes: &'b [u8],
    args: &RunArgs,
) -> Result<(shared::blob::PolicyBlob<'b>, shared::task::ShapeId), String> {
    let blob = decode(bytes).map_err(|e| format!("{}: {e}", args.blob.display()))?;
    let shape = parse_shape(blob.task(), &args.shape)?;
    Ok((blob, shape))
}

/// The `--shape` argument `name` (a name or an index) as a shape of `task`.
fn parse_shape(task: shared::task::TaskId, name: &str) -> Result<shared::task::ShapeId, String> {
    task.spec()
        .parse_shape(name)
        .ok_or_else(|| format!("--shape '{name}' is not a shape of {task} (the blob's task)"))
}

/// The loop's real-time set-up: `--cpu`, `--fifo`, `--mlock`.
fn real_time_setup(args: &RunArgs) -> Result<(), String> {
    if let Some(cpu) = args.cpu {
        runtime::os::pin_to_cpu(cpu)?;
    }
    if let Some(p) = args.fifo {
        runtime::os::set_fifo(p)?;
    }
    if args.mlock {
        runtime::os::lock_memory()?;
    }
    Ok(())
}

/// `--fault-velocity-step CYCLE:JOINT:RAD_S`.
fn velocity_step(text: &str) -> Result<runtime::fci::VelocityStep, String> {
    let bad = || {
        format!(
            "--fault-velocity-step '{text}' is not CYCLE:JOINT:RAD_S (JOINT 1 to 7, RAD_S finite)"
        )
    };
    let parts: Vec<&str> = text.split(':').collect();
    let [cycle, joint, step] = parts[..] else {
        return Err(bad());
    };
    let at_cycle: u64 = cycle.parse().map_err(|_| bad())?;
    let joint: usize = joint.parse().map_err(|_| bad())?;
    let step: f64 = step.parse().map_err(|_| bad())?;
    if !(1..=7).contains(&joint) || !step.is_finite() {
        return Err(bad());
    }
    Ok(runtime::fci::VelocityStep {
        at_cycle,
        joint: joint - 1,
        step,
    })
}

fn run_fci(args: RunArgs, host: String) -> Result<(), String> {
    use runtime::fci::{FciConfig, FciEnd, FciSummary};
    if host.is_empty() {
        return Err("--robot fci:HOST needs the robot's address".into());
    }
    let bytes = read_blob(&args)?;
    let (blob, shape) = load(&bytes, &args)?;
    let arm = match &args.arm {
        None => None,
        Some(name) => Some(
            shared::task::franka::ArmSpec::by_name(name)
                .ok_or_else(|| format!("--arm '{name}' is neither 'panda' nor 'fr3'"))?,
        ),
    };
    let [(x0, x1), (y0, y1)] = shared::task::upush::START_RANGE;
    let start = match args.start.as_deref() {
        None => [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
        Some(&[x, y]) if x.is_finite() && y.is_finite() => [x, y],
        Some(v) => return Err(format!("--start {v:?} must be two finite numbers X,Y in m")),
    };
    let fault = args
        .fault_velocity_step
        .as_deref()
        .map(velocity_step)
        .transpose()?;
    if args.perception_max_age_ms == 0 {
        return Err("--perception-max-age-ms must be at least 1".into());
    }
    let mut controller = ControllerConfig::new(shape);
    controller.resume = args.resume_after_stop;
    real_time_setup(&args)?;
    let config = FciConfig {
        host,
        arm,
        enforce_realtime: matches!(args.realtime, RealtimeArg::Enforce),
        dry_run: args.dry_run,
        perception: args.perception.clone(),
        service: args.service.clone(),
        perception_max_age: Duration::from_millis(args.perception_max_age_ms),
        controller,
        cycles: args.cycles,
        start,
        connect_timeout: Duration::from_secs_f64(args.connect_timeout.clamp(0.0, 1e6)),
        fault,
    };
    let mut summary = FciSummary::default();
    let result = runtime::fci::run(&blob, &config, &mut summary, &count_allocations);
    count_allocations(false);
    let allocations = ALLOCATIONS.load(Ordering::SeqCst);
    result.map_err(|e| e.to_string())?;
    let text = fci_summary_text(&summary, allocations);
    eprintln!("{text}");
    if let Some(path) = &args.summary_json {
        write_atomically(path, &fci_summary_json(&summary, allocations))?;
    }
    match &summary.end {
        FciEnd::Reflex(names) => Err(format!(
            "the robot stopped the motion with a reflex: {names} (clear the robot's error before the next run)"
        )),
        _ => Ok(()),
    }
}

/// Writes `text` to `path` through a temporary file and a rename.
fn write_atomically(path: &std::path::Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn fci_summary_text(s: &runtime::fci::FciSummary, allocations: u64) -> String {
    use runtime::fci::FciEnd;
    let q: Vec<String> = s.connected_q.iter().map(|v| format!("{v:.4}")).collect();
    let mut t = format!(
        "runtime (FCI): {} (FCI v{}), joints at connection [{}]",
        s.arm,
        s.fci_version,
        q.join(", ")
    );
    if s.end == FciEnd::DryRun {
        return t + "; dry run: nothing moved";
    }
    let us = |ns: u64| ns as f64 / 1000.0;
    t += &format!(
        "; start pose reached in {} cycles; episode {} cycles ({} ms of robot time); compute p50 {:.1} us, p99 {:.1} us, max {:.1} us; robot's command success rate min {:.3}, last {:.3}; {} safe stops, {} stale cycles, {} cage breaks, {} objects lost, {} clipped commands; {} allocations in the callback; ended: {}",
        s.start_cycles,
        s.cycles,
        s.robot_ms,
        us(s.compute.quantile(0.5)),
        us(s.compute.quantile(0.99)),
        us(s.compute.max()),
        s.success_rate_min,
        s.success_rate_last,
        s.safe_stops,
        s.stale,
        s.cage_breaks,
        s.objects_lost,
        s.clipped,
        allocations,
        s.end.name()
    );
    if s.end == FciEnd::SignalBeforeEpisode {
        t += " (the move to the start pose brought to rest, MotionFinished sent; no episode)";
    }
    if matches!(s.end, FciEnd::Cycles | FciEnd::Signal) {
        t += &format!(
            " (motion brought to rest in {} cycles, MotionFinished sent)",
            s.ramp_cycles
        );
    }
    t
}

fn fci_summary_json(s: &runtime::fci::FciSummary, allocations: u64) -> String {
    let last = s.last_state.unwrap_or(shared::wire::RobotState::ZERO);
    serde_json::json!({
        "arm": s.arm,
        "fci_version": s.fci_version,
        "connected_q": s.connected_q,
        "start_cycles": s.start_cycles,
        "cycles": s.cycles,
        "robot_ms": s.robot_ms,
        "compute_ns": {"p50": s.compute.quantile(0.5), "p99": s.compute.quantile(0.99),
                       "max": s.compute.max()},
        "command_success_rate": {"min": s.success_rate_min, "last": s.success_rate_last},
        "safe_stops": s.safe_stops,
        "stale_cycles": s.stale,
        "cage_breaks": s.cage_breaks,
        "objects_lost": s.objects_lost,
        "clipped": s.clipped,
        "allocations_in_callback": allocations,
        "end": s.end.name(),
        "reflex": match &s.end { runtime::fci::FciEnd::Reflex(n) => Some(n.clone()), _ => None },
        "ramp_cycles": s.ramp_cycles,
        "outcome": {"success": s.outcome.success, "success_at": s.outcome.success_at,
                    "ended_at": s.outcome.ended_at, "judged": s.outcome.judged},
        "last_state": {"seq": last.seq, "flags": last.flags, "tool_pose": last.tool_pose,
                       "object_pose": last.object_pose, "joints": last.joints},
    })
    .to_string()
}

fn run(args: RunArgs, free_seconds: Option<f64>) -> Result<(), String> {
    if let Some(host) = args.robot.strip_prefix("fci:") {
        if free_seconds.is_some() {
            return Err("`runtime bench` runs against the iceoryx2 robot only".into());
        }
        let host = host.to_string();
        return run_fci(args, host);
    }
    if args.robot != "iceoryx2" {
        return Err(format!(
            "--robot '{}' is neither 'iceoryx2' nor 'fci:HOST'",
            args.robot
        ));
    }
    if args.dry_run || args.arm.is_some() || args.fault_velocity_step.is_some() {
        return Err("--dry-run, --arm and --fault-velocity-step are for --robot fci:HOST".into());
    }
    let bytes = read_blob(&args)?;
    let (blob, shape) = load(&bytes, &args)?;
    let mut controller = ControllerConfig::new(shape);
    controller.resume = args.resume_after_stop;
    let (pacing, cycles) = match (args.mode, free_seconds) {
        (_, Some(s)) => {
            if !(s.is_finite() && s > 0.0) {
                return Err(format!("--seconds {s} must be positive"));
            }
            (Pacing::FreeRun, Some((s * 1000.0) as u64))
        }
        (ModeArg::Lockstep, None) => (
            Pacing::LockStep {
                state_timeout: Duration::from_millis(args.state_timeout_ms),
            },
            args.cycles,
        ),
        (ModeArg::Free, None) => (Pacing::FreeRun, args.cycles),
    };
    real_time_setup(&args)?;
    let config = RunConfig {
        service: args.service,
        pacing,
        controller,
        cycles,
        telemetry_every: 100,
        give_up_after: args.give_up_after.max(1),
        connect_timeout: Duration::from_secs_f64(args.connect_timeout.clamp(0.0, 1e6)),
    };
    let mut summary = RunSummary::default();
    let result = runtime::run(&blob, &config, &mut summary, &count_allocations);
    count_allocations(false);
    let allocations = ALLOCATIONS.load(Ordering::SeqCst);
    result.map_err(|e| e.to_string())?;
    eprintln!("{}", summary_text(&summary, allocations));
    if let Some(path) = &args.summary_json {
        write_atomically(path, &summary_json(&summary, allocations))?;
    }
    Ok(())
}

/// A state of the blob's task whose object, of `shape` (the controller refuses a state that names
/// another shape), drifts each call, so nothing is constant-folded.
fn bench_state(
    task: shared::task::TaskId,
    shape: shared::task::ShapeId,
    k: u64,
) -> shared::wire::RobotState {
    let mut s = shared::wire::RobotState::ZERO;
    s.shape = shape.0 as u16;
    s.seq = k + 1;
    s.stamp_ns = k * 1_000_000;
    s.task = task as u16;
    let d = (k % 1000) as f64 * 1e-4;
    match task {
        shared::task::TaskId::PandaUPush => {
            s.joints = shared::task::franka::READY_POSE;
            s.tool_pose = [0.45, 0.25, 0.12, 0.0, 0.0, -std::f64::consts::FRAC_PI_2];
            s.object_pose = [0.45, 0.18 + d, 0.032, 0.0, 0.0, 0.3];
        }
        shared::task::TaskId::VPush => {
            s.tool_pose = [1.0, 2.5, 0.05, 0.0, 0.0, 0.0];
            s.joints[..3].copy_from_slice(&[1.0, 2.5, 0.0]);
            s.object_pose = [1.3 + d, 2.5, 0.05, 0.0, 0.0, 0.2];
        }
        shared::task::TaskId::Scoop => {
            s.joints[..4].copy_from_slice(&[0.03, 0.0, 0.06, 0.0]);
            s.tool_pose = [0.0, 0.0, 0.03, 0.0, 0.0, 0.0];
            s.object_pose = [d, 0.0, 0.015, 0.0, 0.0, 0.0];
        }
        shared::task::TaskId::Catch => {
            s.tool_pose = [25.0, 5.0, 0.0, 0.0, 0.0, 0.0];
            s.joints[0] = 25.0;
            s.object_pose = [28.0 + d, 8.0, 0.0, 0.0, 0.0, 0.0];
        }
    }
    s
}

fn kernel_bench(path: &std::path::Path, iterations: u64, shape: &str) -> Result<(), String> {
    use std::time::Instant;
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let blob = decode(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    if iterations == 0 {
        return Err("--iterations must be at least 1".into());
    }
    let task = blob.task();
    let shape = parse_shape(task, shape)?;
    let mut obs = [0.0f32; shared::task::MAX_OBSERVATION];
    let mut out = [0.0f32; shared::task::MAX_ACTION];
    let mut infer = runtime::histogram::Histogram::default();
    let mut mee = runtime::histogram::Histogram::default();
    let mut step = runtime::histogram::Histogram::default();
    let mut sink = 0.0f64;
    for k in 0..iterations {
        let s = bench_state(task, shape, k);
        let n = shared::task::observation::observe(&blob.morphology, shape, &s, &mut obs)
            .map_err(|e| e.to_string())?;
        let t = Instant::now();
        let r = blob.network.infer(&obs[..n], &mut out);
        infer.record(t.elapsed().as_nanos() as u64);
        if r.is_err() {
            return Err("inference refused the observation".into());
        }
        let t = Instant::now();
        sink += shared::mee::min_escape_energy(&blob.morphology, shape, &s);
        mee.record(t.elapsed().as_nanos() as u64);
        sink += out[0] as f64;
    }
    let mut controller = shared::control::Controller::new(&blob, ControllerConfig::new(shape))
        .map_err(|e| e.to_string())?;
    for k in 0..iterations {
        let s = bench_state(task, shape, k);
        let t = Instant::now();
        let cmd = controller.step(Some(&s), s.stamp_ns);
        step.record(t.elapsed().as_nanos() as u64);
        sink += cmd.velocity[0];
    }
    let row = |name: &str, h: &runtime::histogram::Histogram| {
        println!(
            "{name:<22} p50 {:>7.2} us  p99 {:>7.2} us  p99.9 {:>7.2} us  max {:>8.2} us",
            h.quantile(0.5) as f64 / 1e3,
            h.quantile(0.99) as f64 / 1e3,
            h.quantile(0.999) as f64 / 1e3,
            h.max() as f64 / 1e3
        )
    };
    println!(
        "{task}, shape {}: {iterations} calls each ({} observations, {} layers; 100 ns histogram buckets)",
        shape.0,
        blob.network.input_width(),
        blob.network.layers().len()
    );
    row("int8 inference", &infer);
    row("fast MEE", &mee);
    row("Controller::step", &step);
    // Keeps the results alive so the optimiser cannot drop the work.
    std::hint::black_box(sink);
    Ok(())
}

fn monitor(service: &str, count: Option<u64>, timeout: f64, json: bool) -> Result<(), String> {
    if !(timeout.is_finite() && timeout > 0.0) {
        return Err(format!(
            "--timeout {timeout} must be a positive number of seconds"
        ));
    }
    let mut out = std::io::stdout().lock();
    let seen = runtime::monitor::watch(
        service,
        count,
        Duration::from_secs_f64(timeout),
        json,
        &mut out,
    )
    .map_err(|e| e.to_string())?;
    eprintln!("runtime monitor: {seen} telemetry messages from '{service}'");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => run(a, None),
        Command::Bench { run: a, seconds } => run(a, Some(seconds)),
        Command::KernelBench {
            blob,
            iterations,
            shape,
        } => kernel_bench(&blob, iterations, &shape),
        Command::Monitor {
            service,
            count,
            timeout,
            json,
        } => monitor(&service, count, timeout, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
