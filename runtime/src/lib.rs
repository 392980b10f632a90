//! The 1 kHz CageCoOpt runtime: loads a policy blob and drives `shared::control::Controller`
//! over iceoryx2 against a robot (or `firmware-sim serve`), recording timing into fixed
//! histograms and publishing telemetry. It never links the simulator.
//!
//! The loop allocates nothing after setup: the blob's bytes, the controller and the histograms
//! are created before the first cycle, and iceoryx2 0.9.3's `send_copy`/`receive` were measured
//! allocation-free (`docs/realtime.md`). Telemetry goes out on a thread of its own
//! ([`telemetry`]), so a monitor that joins mid-run costs the loop nothing. The binary counts
//! the loop thread's allocations and reports them.

#![deny(unsafe_op_in_unsafe_fn)]

pub mod fci;
pub mod histogram;
pub mod monitor;
pub mod os;
pub mod telemetry;

use std::time::{Duration, Instant};

use shared::blob::PolicyBlob;
use shared::control::{Controller, ControllerConfig};
use shared::task::CONTROL_PERIOD_NS;
use shared::task::success::Judge;
use shared::wire::{Command, RobotState, command_flags, state_flags};

use histogram::Histogram;
use shared::ports::{PortError, RuntimePorts};
use telemetry::{TelemetryError, TelemetrySender, TelemetryThread};

/// How cycles are paced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pacing {
    /// A cycle per new robot state (the robot paces; deterministic with a lock-step robot).
    LockStep {
        /// Wall-clock wait for a new state before the cycle counts as stale.
        state_timeout: Duration,
    },
    /// A cycle every 1 ms of wall-clock time.
    FreeRun,
}

/// What `run` is asked.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Service prefix.
    pub service: String,
    /// Pacing.
    pub pacing: Pacing,
    /// Controller settings.
    pub controller: ControllerConfig,
    /// Stop after this many cycles (None: until interrupted or the robot goes away for good).
    /// Lock-step counts the robot's cycles: the run ends once it has answered the state `N - 1`
    /// sequence numbers after the first it saw, however many stale turns its loop took on the
    /// way (a late or lost state costs a turn, not a robot cycle). Free-run counts loop turns.
    pub cycles: Option<u64>,
    /// Publish telemetry every this many cycles.
    pub telemetry_every: u64,
    /// Lock-step: give up after this many stale cycles in a row (the robot is gone).
    pub give_up_after: u64,
    /// How long to wait for the robot's first state.
    pub connect_timeout: Duration,
}

/// What a run measured.
#[derive(Default)]
pub struct RunSummary {
    /// Cycles run (loop turns, stale ones included).
    pub cycles: u64,
    /// Robot cycles spanned: newest state's sequence number minus the first's, plus one.
    pub robot_cycles: u64,
    /// Compute time per cycle, ns.
    pub compute: Histogram,
    /// |actual - nominal| period, ns (free-run only).
    pub period_error: Histogram,
    /// Commands sent in time among the last 100 (libfranka's `control_command_success_rate`).
    pub command_success_rate: f64,
    /// Safe stops.
    pub safe_stops: u32,
    /// Stale cycles.
    pub stale: u64,
    /// Cage breaks.
    pub cage_breaks: u32,
    /// Times the object left the cage for good (the cage monitor's `OBJECT_LOST`).
    pub objects_lost: u32,
    /// The last state used.
    pub last_state: Option<RobotState>,
    /// Why the run ended.
    pub end: RunEnd,
    /// Cycles of the graceful end: commands flagged `FINISHING`, from [`Controller::finish`] to
    /// the command at rest (which carries `EPISODE_DONE` instead).
    pub ramp_cycles: u64,
    /// The episode as the task's rules judge the robot's states after each policy period
    /// (`shared::task::success`).
    pub outcome: Outcome,
}

/// The episode's outcome by the task's success rule.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    /// Policy periods judged.
    pub judged: u64,
    /// The rule holds at the last judged state (Scoop: the cube, lifted in time, still up).
    pub success: bool,
    /// Robot cycles (from the first state) when the rule first held.
    pub success_at: Option<u64>,
    /// Robot cycles when a state first ended the episode by the rules (object lost, dropped or
    /// out of the world): in training the episode would have stopped there.
    pub ended_at: Option<u64>,
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RunEnd {
    /// Still running.
    #[default]
    Running,
    /// The cycle count was reached; the motion was brought to rest and `EPISODE_DONE` sent.
    Cycles,
    /// SIGINT or SIGTERM; the motion was brought to rest and `EPISODE_DONE` sent.
    Signal,
    /// A second SIGINT or SIGTERM during the ramp to rest: ended at once, the robot's own
    /// reflex stops it.
    SecondSignal,
    /// The robot ended the session (`SESSION_END`): it had braked.
    RobotEnded,
    /// The robot stopped answering.
    RobotLost,
}

impl RunEnd {
    /// The name the summary prints.
    pub fn name(self) -> &'static str {
        match self {
            RunEnd::Running => "running",
            RunEnd::Cycles => "cycles",
            RunEnd::Signal => "signal",
            RunEnd::SecondSignal => "second-signal",
            RunEnd::RobotEnded => "robot-ended",
            RunEnd::RobotLost => "robot-lost",
        }
    }
}

/// Why `run` stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Ipc(#[from] PortError),
    /// Telemetry could not be published (reported once the run is over).
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    /// The robot serves another task than the blob's.
    #[error(
        "the robot on '{service}' serves task code {robot} but the blob is for {blob}: refusing to run"
    )]
    WrongTask {
        /// Service prefix.
        service: String,
        /// The robot's task code.
        robot: u16,
        /// The blob's task.
        blob: shared::task::TaskId,
    },
    /// No state arrived from the robot.
    #[error(
        "no robot state on '{service}' within {waited:?}: is `firmware-sim serve` (or the robot bridge) running on that service?"
    )]
    NoRobot {
        /// Service prefix.
        service: String,
        /// How long it waited.
        waited: Duration,
    },
    /// The controller could not be built.
    #[error(transparent)]
    Controller(#[from] shared::control::ControllerError),
}

/// The last 100 commands: in time or not.
struct SuccessWindow {
    bits: [bool; 100],
    next: usize,
    filled: usize,
}

impl SuccessWindow {
    fn push(&mut self, ok: bool) {
        self.bits[self.next] = ok;
        self.next = (self.next + 1) % 100;
        self.filled = (self.filled + 1).min(100);
    }
    fn rate(&self) -> f64 {
        if self.filled == 0 {
            return 1.0;
        }
        self.bits[..self.filled].iter().filter(|b| **b).count() as f64 / self.filled as f64
    }
}

/// Runs `blob` until the cycle count, an interrupt, or (lock-step) a lost robot. `in_loop` is
/// called with `true` once everything is built, just before the first cycle, and with `false`
/// after the last, before anything is torn down (the binary counts allocations in between).
pub fn run(
    blob: &PolicyBlob<'_>,
    config: &RunConfig,
    summary: &mut RunSummary,
    in_loop: &dyn Fn(bool),
) -> Result<(), RunError> {
    let ports = RuntimePorts::open(&config.service)?;
    let mut controller = Controller::new(blob, config.controller)?;
    // iceoryx2 sets up signal handling state on the node's first wait, and a connection the
    // first time a sample crosses it: both belong to setup, so the loop starts once the robot's
    // first state is here (its ports exist by then).
    if ports.stop_requested(Duration::ZERO) {
        summary.end = RunEnd::Signal;
        return Ok(());
    }
    let waiting = Instant::now();
    let first = loop {
        if let Some(s) = ports.newest_state()? {
            break s;
        }
        if ports.stop_requested(Duration::from_millis(1)) {
            summary.end = RunEnd::Signal;
            return Ok(());
        }
        if waiting.elapsed() >= config.connect_timeout {
            return Err(RunError::NoRobot {
                service: config.service.clone(),
                waited: config.connect_timeout,
            });
        }
    };
    ports.update_connections()?;
    let (mut telemetry_out, publishing) = TelemetryThread::spawn(&config.service)?;
    in_loop(true);
    let result = cycles(
        blob,
        config,
        summary,
        &ports,
        &mut telemetry_out,
        &mut controller,
        first,
    );
    in_loop(false);
    let published = publishing.finish();
    result?;
    published?;
    Ok(())
}

/// The loop itself; `first` is the robot's first state (the first cycle's input).
fn cycles(
    blob: &PolicyBlob<'_>,
    config: &RunConfig,
    summary: &mut RunSummary,
    ports: &RuntimePorts,
    telemetry_out: &mut TelemetrySender,
    controller: &mut Controller<'_>,
    first: RobotState,
) -> Result<(), RunError> {
    let first_seq = first.seq;
    let mut pending = Some(first);
    let mut window = SuccessWindow {
        bits: [true; 100],
        next: 0,
        filled: 0,
    };
    let period = Duration::from_nanos(CONTROL_PERIOD_NS);
    let mut telemetry_seq = 0u64;
    let mut checked_task = false;
    let mut last_seq = 0u64;
    let mut stale_in_a_row = 0u64;
    let mut first_stamp: Option<(u64, Instant)> = None;
    let mut judged = Judged {
        judge: Judge::new(
            blob.task(),
            blob.morphology.clone(),
            config.controller.shape,
            u32::MAX,
            &first,
        ),
        first_seq,
        period: u64::from(blob.period_cycles.max(1)),
        next: first_seq + u64::from(blob.period_cycles.max(1)),
    };
    let mut robot_now = 0u64;
    let start = Instant::now();
    let mut next_deadline = start + period;
    let mut last_cycle_start = start;
    // The signals seen when the graceful end began: one more cuts it short.
    let mut finishing: Option<u32> = None;
    loop {
        let done = match config.pacing {
            Pacing::LockStep { .. } => summary.robot_cycles,
            Pacing::FreeRun => summary.cycles,
        };
        match finishing {
            None => {
                let end = if config.cycles.is_some_and(|n| done >= n) {
                    Some(RunEnd::Cycles)
                } else if ports.stop_requested(Duration::ZERO) {
                    Some(RunEnd::Signal)
                } else {
                    None
                };
                if let Some(end) = end {
                    controller.finish();
                    summary.end = end;
                    finishing = Some(ports.signals(Duration::ZERO));
                }
            }
            Some(seen) => {
                if ports.signals(Duration::ZERO) > seen {
                    summary.end = RunEnd::SecondSignal;
                    break;
                }
            }
        }
        // Wait for the cycle's input.
        let state = if let Some(s) = pending.take() {
            Some(s)
        } else {
            match config.pacing {
                Pacing::LockStep { state_timeout } => {
                    let waited = Instant::now();
                    loop {
                        if let Some(s) = ports.newest_state()?
                            && s.seq > last_seq
                        {
                            break Some(s);
                        }
                        if waited.elapsed() >= state_timeout {
                            break None;
                        }
                        std::thread::sleep(Duration::from_micros(10));
                    }
                }
                Pacing::FreeRun => {
                    let now = Instant::now();
                    if now < next_deadline {
                        sleep_until(next_deadline);
                    }
                    next_deadline += period;
                    ports.newest_state()?
                }
            }
        };
        let cycle_start = Instant::now();
        if matches!(config.pacing, Pacing::FreeRun) && summary.cycles > 0 {
            let actual = cycle_start.duration_since(last_cycle_start).as_nanos() as i64;
            summary
                .period_error
                .record((actual - CONTROL_PERIOD_NS as i64).unsigned_abs());
        }
        last_cycle_start = cycle_start;
        if let Some(s) = state
            && s.flags & state_flags::SESSION_END != 0
        {
            // The robot braked and ends the session: its last state is the episode's end (the
            // brake changes no pose); answer, and stop.
            judged.see(&s, &mut summary.outcome);
            ports.publish(&Command {
                seq: s.seq,
                stamp_ns: s.stamp_ns,
                flags: command_flags::EPISODE_DONE,
                task: blob.task() as u16,
                reserved: 0,
                velocity: [0.0; shared::task::MAX_ACTION],
            })?;
            summary.end = RunEnd::RobotEnded;
            break;
        }
        if let Some(s) = &state {
            if !checked_task {
                if s.task != blob.task() as u16 {
                    return Err(RunError::WrongTask {
                        service: config.service.clone(),
                        robot: s.task,
                        blob: blob.task(),
                    });
                }
                checked_task = true;
            }
            last_seq = last_seq.max(s.seq);
            summary.robot_cycles = last_seq.saturating_sub(first_seq) + 1;
            judged.see(s, &mut summary.outcome);
            stale_in_a_row = 0;
            summary.last_state = Some(*s);
        } else {
            stale_in_a_row += 1;
        }
        // The robot's clock now: in lock-step the robot's time is whatever its newest state says;
        // in free-run it runs with the wall clock from the first state on.
        if let Some(s) = &state
            && first_stamp.is_none()
        {
            first_stamp = Some((s.stamp_ns, cycle_start));
        }
        robot_now = match (config.pacing, first_stamp) {
            (Pacing::LockStep { .. }, _) => state.map_or(robot_now, |s| robot_now.max(s.stamp_ns)),
            (Pacing::FreeRun, Some((stamp, at))) => {
                stamp + cycle_start.duration_since(at).as_nanos() as u64
            }
            (Pacing::FreeRun, None) => 0,
        };
        let cmd = controller.step(state.as_ref(), robot_now);
        ports.publish(&cmd)?;
        if cmd.flags & command_flags::FINISHING != 0 {
            summary.ramp_cycles += 1;
        }
        let compute = cycle_start.elapsed();
        summary.compute.record(compute.as_nanos() as u64);
        if compute >= period {
            controller.record_deadline_miss();
        }
        window.push(compute < period && state.is_some());
        summary.cycles += 1;
        if summary.cycles.is_multiple_of(config.telemetry_every) {
            telemetry_seq += 1;
            telemetry_out.send(telemetry::message(
                telemetry_seq,
                start.elapsed().as_nanos() as u64,
                controller,
                &cmd,
                window.rate(),
                &summary.compute,
            ));
        }
        if cmd.flags & command_flags::EPISODE_DONE != 0 {
            break;
        }
        if matches!(config.pacing, Pacing::LockStep { .. })
            && stale_in_a_row >= config.give_up_after
        {
            summary.end = RunEnd::RobotLost;
            break;
        }
    }
    let c = controller.counters();
    summary.safe_stops = c.safe_stops;
    summary.stale = c.stale;
    summary.cage_breaks = c.cage_breaks;
    summary.objects_lost = c.objects_lost;
    summary.command_success_rate = window.rate();
    Ok(())
}

/// The task's rules over the robot's states: the state reached by each policy period is
/// judged, as training judges the state after each action.
pub(crate) struct Judged {
    pub(crate) judge: Judge,
    pub(crate) first_seq: u64,
    pub(crate) period: u64,
    /// The sequence number of the next state to judge.
    pub(crate) next: u64,
}

impl Judged {
    /// Judges `s` if it is the next period's state, or newer (a newer state stands in for a
    /// dropped one).
    pub(crate) fn see(&mut self, s: &RobotState, o: &mut Outcome) {
        if s.seq < self.next {
            return;
        }
        while self.next <= s.seq {
            self.next += self.period;
        }
        let v = self.judge.judge(s);
        let at = s.seq - self.first_seq;
        o.judged += 1;
        o.success = v.success;
        if v.success && o.success_at.is_none() {
            o.success_at = Some(at);
        }
        if v.terminated && o.ended_at.is_none() {
            o.ended_at = Some(at);
        }
    }
}

/// Sleeps most of the way, then spins.
fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now + Duration::from_micros(200) {
        std::thread::sleep(deadline - now - Duration::from_micros(200));
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
}
