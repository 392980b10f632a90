//! `firmware-sim serve`: one scene served over iceoryx2 as a robot would serve itself to a lab
//! PC (docs/realtime.md): a state every 1 ms cycle, the newest command applied, a missing command
//! extrapolated from the last one, and after [`REFLEX_MISSED_COMMANDS`] missing commands in a row
//! a reflex stop reported in the state flags, cleared when commands return.
//!
//! Modes: lock-step (a cycle ends when the command answering its state arrives, or after a
//! wall-clock timeout counts it missing: deterministic, as fast as both sides go) and free-run
//! (1 kHz on the wall clock). Fault injection draws from its own seeded generator, so a faulty run
//! is as repeatable as a clean one in lock-step.

pub use shared::ports::{PortError, RobotPorts};

use std::time::{Duration, Instant};

use shared::task::CONTROL_PERIOD_NS;
use shared::task::franka::REFLEX_MISSED_COMMANDS;
use shared::wire::{Command, RobotState, command_flags, state_flags};

use crate::scene::{Scene, SceneConfig, SceneError};
use shared::rng::Rng;

/// How cycles are paced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// A cycle ends when its command arrives (or its timeout passes).
    LockStep,
    /// A cycle every 1 ms of wall-clock time.
    FreeRun,
}

/// Faults to inject, all drawn from `seed`.
#[derive(Clone, Debug, PartialEq)]
pub struct Faults {
    /// Seed of the fault generator.
    pub seed: u64,
    /// Probability that a state is never published.
    pub drop: f64,
    /// Probability that a state is published `delay_cycles` late instead (out of order).
    pub delay: f64,
    /// How late a delayed state comes, cycles.
    pub delay_cycles: u32,
    /// Sigma of Gaussian noise on the published object position (m) and yaw (rad).
    pub noise: f64,
    /// At this cycle the robot freezes for `freeze_ms` (no state, no step).
    pub freeze_at: Option<u64>,
    /// Length of the freeze, ms.
    pub freeze_ms: u64,
    /// At this cycle the process aborts (no cleanup, as a crash).
    pub abort_at: Option<u64>,
    /// From this cycle on, for `nan_cycles` cycles, the published object pose is NaN (a broken
    /// motion-capture reading).
    pub nan_at: Option<u64>,
    /// Cycles of NaN states.
    pub nan_cycles: u64,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            seed: 0,
            drop: 0.0,
            delay: 0.0,
            delay_cycles: 5,
            noise: 0.0,
            freeze_at: None,
            freeze_ms: 0,
            abort_at: None,
            nan_at: None,
            nan_cycles: 1,
        }
    }
}

/// Everything `serve` needs.
#[derive(Clone, Debug)]
pub struct ServeConfig {
    /// The scene.
    pub scene: SceneConfig,
    /// The service name prefix.
    pub service: String,
    /// Pacing.
    pub mode: Mode,
    /// Stop after this many cycles (None: until interrupted).
    pub cycles: Option<u64>,
    /// Lock-step: how long to wait for a cycle's command before counting it missing.
    pub cycle_timeout: Duration,
    /// Faults to inject.
    pub faults: Faults,
}

/// What a served run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ServeSummary {
    /// Cycles run.
    pub cycles: u64,
    /// Commands applied.
    pub commands: u64,
    /// Cycles without a fresh command.
    pub missed: u64,
    /// Reflex stops.
    pub reflex_stops: u64,
    /// Commands refused for naming another task.
    pub wrong_task: u64,
    /// Cycles in which the robot clipped the command to a limit.
    pub clipped: u64,
    /// States dropped and delayed by fault injection.
    pub dropped: u64,
    /// States delayed by fault injection.
    pub delayed: u64,
    /// States published with a NaN object pose by fault injection.
    pub nan_states: u64,
    /// Free-run: cycles that started late.
    pub overruns: u64,
    /// Cycles of the runtime's graceful end: commands flagged `FINISHING`, ramping to rest.
    pub ramp_cycles: u64,
    /// How the session ended.
    pub end: SessionEnd,
    /// The last state.
    pub last_state: Option<RobotState>,
}

/// How a served session ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SessionEnd {
    /// Still serving.
    #[default]
    Serving,
    /// The runtime ended the episode: its motion at rest, a command flagged `EPISODE_DONE`.
    EpisodeDone,
    /// The cycle budget (`--cycles`) was spent.
    Cycles,
    /// SIGINT or SIGTERM.
    Signal,
}

impl SessionEnd {
    /// The name the summary prints.
    pub fn name(self) -> &'static str {
        match self {
            SessionEnd::Serving => "serving",
            SessionEnd::EpisodeDone => "episode-done",
            SessionEnd::Cycles => "cycles",
            SessionEnd::Signal => "signal",
        }
    }
}

/// Why serving failed.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The scene could not be built.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// iceoryx2 failed.
    #[error(transparent)]
    Ipc(#[from] PortError),
}

/// The robot side of the 1 ms cycle, independent of transport and pacing: which command
/// applies, the reflex, and how far the physics advances.
pub struct Robot {
    scene: Scene,
    /// Nanoseconds of simulated time not yet stepped.
    pending_ns: u64,
    physics_dt_ns: u64,
    missed_in_a_row: u32,
    reflex: bool,
    last_applied_seq: u64,
    cycle: u64,
    /// Counters.
    pub summary: ServeSummary,
}

impl Robot {
    /// A robot over a new scene.
    pub fn new(config: SceneConfig) -> Result<Robot, SceneError> {
        let scene = Scene::new(config)?;
        let physics_dt_ns = (scene.dt() * 1e9).round() as u64;
        Ok(Robot {
            scene,
            pending_ns: 0,
            physics_dt_ns,
            missed_in_a_row: 0,
            reflex: false,
            last_applied_seq: 0,
            cycle: 0,
            summary: ServeSummary::default(),
        })
    }

    /// The state that opens the current cycle: sequence number = cycle + 1, stamped with the
    /// cycle's start on the robot's clock.
    pub fn state(&mut self) -> RobotState {
        let mut s = self.scene.state();
        s.seq = self.cycle + 1;
        s.stamp_ns = self.cycle * CONTROL_PERIOD_NS;
        if self.reflex {
            s.flags |= state_flags::REFLEX_STOP;
        }
        s
    }

    /// Ends the current cycle with `command` (the one answering its state, or None if none came):
    /// applies it or extrapolates the last one, runs the reflex, and advances the physics by 1 ms.
    pub fn finish_cycle(&mut self, command: Option<&Command>) {
        let task = self.scene.config().task() as u16;
        match command {
            Some(c) if c.task != task => {
                self.summary.wrong_task += 1;
                self.miss();
            }
            Some(c) => {
                self.summary.commands += 1;
                if c.flags & command_flags::FINISHING != 0 {
                    self.summary.ramp_cycles += 1;
                }
                self.missed_in_a_row = 0;
                self.reflex = false;
                self.last_applied_seq = c.seq;
                self.scene.set_command(&c.velocity);
            }
            None => self.miss(),
        }
        self.pending_ns += CONTROL_PERIOD_NS;
        while self.pending_ns >= self.physics_dt_ns {
            self.scene.step();
            self.pending_ns -= self.physics_dt_ns;
        }
        if self.scene.last_flags()
            & (state_flags::JOINT_LIMIT_CLIPPED | state_flags::CARTESIAN_LIMIT_CLIPPED)
            != 0
        {
            self.summary.clipped += 1;
        }
        self.cycle += 1;
        self.summary.cycles = self.cycle;
    }

    fn miss(&mut self) {
        self.summary.missed += 1;
        self.missed_in_a_row += 1;
        if self.missed_in_a_row >= REFLEX_MISSED_COMMANDS && !self.reflex {
            self.reflex = true;
            self.summary.reflex_stops += 1;
            self.scene.halt();
        }
    }

    /// Brakes the arm at once and drops the command (the robot ending its session; not a reflex
    /// and not counted as one).
    pub fn halt(&mut self) {
        self.scene.halt();
    }

    /// The newest sequence number a command was applied for.
    pub fn last_applied_seq(&self) -> u64 {
        self.last_applied_seq
    }

    /// Cycles run.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }
}

/// Faults between the robot and the wire.
struct Injector {
    faults: Faults,
    rng: Rng,
    held: std::collections::VecDeque<(u64, RobotState)>,
}

impl Injector {
    /// What to publish this cycle: the state (possibly noisy), unless dropped or delayed, plus
    /// any delayed state now due.
    fn outgoing(
        &mut self,
        cycle: u64,
        mut state: RobotState,
        summary: &mut ServeSummary,
        out: &mut Vec<RobotState>,
    ) {
        let f = &self.faults;
        if f.nan_at
            .is_some_and(|at| cycle >= at && cycle < at + f.nan_cycles)
        {
            state.object_pose = [f64::NAN; 6];
            state.flags |= state_flags::OBJECT_LOST;
            summary.nan_states += 1;
        }
        if f.noise > 0.0 {
            state.object_pose[0] += self.rng.normal(0.0, f.noise);
            state.object_pose[1] += self.rng.normal(0.0, f.noise);
            state.object_pose[5] += self.rng.normal(0.0, f.noise);
        }
        let roll = self.rng.unit();
        if roll < f.drop {
            summary.dropped += 1;
        } else if roll < f.drop + f.delay {
            summary.delayed += 1;
            self.held.push_back((cycle + f.delay_cycles as u64, state));
        } else {
            out.push(state);
        }
        while self.held.front().is_some_and(|(due, _)| *due <= cycle) {
            if let Some((_, s)) = self.held.pop_front() {
                out.push(s);
            }
        }
    }
}

/// Serves `config` until its cycle count is reached, or forever. Returns the run's summary.
pub fn serve(config: &ServeConfig) -> Result<ServeSummary, ServeError> {
    let mut robot = Robot::new(config.scene.clone())?;
    let ports = RobotPorts::open(&config.service)?;
    let mut injector = Injector {
        rng: Rng::new(config.faults.seed),
        faults: config.faults.clone(),
        held: Default::default(),
    };
    let mut outgoing = Vec::with_capacity(16);
    let period = Duration::from_nanos(CONTROL_PERIOD_NS);
    let mut next_deadline = Instant::now() + period;
    let mut newest: Option<Command> = None;
    loop {
        let cycle = robot.cycle();
        let end = if config.cycles.is_some_and(|n| cycle >= n) {
            Some(SessionEnd::Cycles)
        } else if ports.stop_requested(Duration::ZERO) {
            Some(SessionEnd::Signal)
        } else {
            None
        };
        if let Some(end) = end {
            robot.halt();
            end_session(&ports, &mut robot, config)?;
            robot.summary.end = end;
            break;
        }
        if config.faults.abort_at == Some(cycle) {
            eprintln!("firmware-sim: aborting at cycle {cycle} (fault injection)");
            std::process::abort();
        }
        if config.faults.freeze_at == Some(cycle) {
            std::thread::sleep(Duration::from_millis(config.faults.freeze_ms));
        }
        let state = robot.state();
        outgoing.clear();
        injector.outgoing(cycle, state, &mut robot.summary, &mut outgoing);
        for s in &outgoing {
            ports.publish(s)?;
        }
        let command = match config.mode {
            Mode::LockStep => wait_for(&ports, &state, cycle == 0, config.cycle_timeout)?,
            Mode::FreeRun => {
                let now = Instant::now();
                if now < next_deadline {
                    sleep_until(next_deadline);
                } else if now > next_deadline + period {
                    robot.summary.overruns += 1;
                }
                next_deadline += period;
                let last = robot.last_applied_seq();
                ports.drain_commands(|c| {
                    if free_run_takes(c, last) && newest.is_none_or(|n| c.seq >= n.seq) {
                        newest = Some(*c);
                    }
                })?;
                newest.take()
            }
        };
        robot.finish_cycle(command.as_ref());
        robot.summary.last_state = Some(state);
        if command.as_ref().is_some_and(ends_episode) {
            robot.summary.end = SessionEnd::EpisodeDone;
            break;
        }
    }
    Ok(robot.summary)
}

/// Free-run: whether the robot acts on `c`, the last state it acted on having been `last`. A
/// command is new if it answers a newer state, or if it ends the episode: the runtime's loop
/// turns on its own clock, so its last command may answer a state an earlier command answered
/// (a turn without a new state), and taking that for a repeat would leave the robot serving a
/// runtime that has gone.
fn free_run_takes(c: &Command, last: u64) -> bool {
    c.seq > last || ends_episode(c)
}

/// Lock-step: whether `c` is the answer to the state numbered `seq`, or ends the episode
/// (whichever state it answers: the runtime has stopped either way).
fn lockstep_takes(c: &Command, seq: u64) -> bool {
    c.seq == seq || ends_episode(c)
}

fn ends_episode(c: &Command) -> bool {
    c.flags & command_flags::EPISODE_DONE != 0
}

/// The longest the robot waits for the runtime's answer to its `SESSION_END` state.
const SESSION_END_WAIT: Duration = Duration::from_millis(50);

/// Ends the session from the robot's side: publishes the next state flagged `SESSION_END`
/// (the arm braked) and, if a runtime has been answering, waits for its answer (at most the
/// lock-step cycle timeout and [`SESSION_END_WAIT`]), so that a runtime in its cycle sees the
/// end instead of a robot gone silent. The answer is not applied: the robot steps no more.
fn end_session(
    ports: &RobotPorts,
    robot: &mut Robot,
    config: &ServeConfig,
) -> Result<(), ServeError> {
    let mut last = robot.state();
    last.flags |= state_flags::SESSION_END;
    ports.publish(&last)?;
    if robot.summary.commands == 0 {
        return Ok(());
    }
    let wait = match config.mode {
        Mode::LockStep => config.cycle_timeout.min(SESSION_END_WAIT),
        Mode::FreeRun => SESSION_END_WAIT,
    };
    let start = Instant::now();
    let mut answered = false;
    while !answered && start.elapsed() < wait {
        ports.drain_commands(|c| answered |= c.seq == last.seq)?;
        std::thread::sleep(Duration::from_micros(20));
    }
    Ok(())
}

/// How often the first state is published again while the runtime is not there yet.
const FIRST_STATE_REPEAT: Duration = Duration::from_millis(5);

/// Lock-step: waits for the command answering `state`. The very first cycle waits without a
/// timeout, for the runtime to start, and publishes its state again every few milliseconds so
/// that a subscriber that connects late sees it (the sequence number tells repeats apart).
fn wait_for(
    ports: &RobotPorts,
    state: &RobotState,
    first: bool,
    timeout: Duration,
) -> Result<Option<Command>, ServeError> {
    let seq = state.seq;
    let start = Instant::now();
    let mut last_publish = start;
    let mut found = None;
    loop {
        ports.drain_commands(|c| {
            if lockstep_takes(c, seq) {
                found = Some(*c);
            }
        })?;
        if found.is_some() {
            return Ok(found);
        }
        if !first && start.elapsed() >= timeout {
            return Ok(None);
        }
        if ports.stop_requested(Duration::ZERO) {
            return Ok(None);
        }
        if first && last_publish.elapsed() >= FIRST_STATE_REPEAT {
            ports.publish(state)?;
            last_publish = Instant::now();
        }
        std::thread::sleep(Duration::from_micros(20));
    }
}

/// Sleeps most of the way, then spins: `sleep` alone wakes late by the scheduler's slack.
fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now + Duration::from_micros(200) {
        std::thread::sleep(deadline - now - Duration::from_micros(200));
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_episode_end_is_taken_whatever_state_it_answers_and_other_repeats_are_not() {
        let command = |seq, flags| Command {
            seq,
            flags,
            ..Command::ZERO
        };
        let done = command_flags::EPISODE_DONE;
        // Free-run, the robot having acted on the answer to state 7.
        assert!(free_run_takes(&command(8, 0), 7));
        assert!(
            !free_run_takes(&command(7, 0), 7),
            "a repeat is not acted on twice"
        );
        assert!(!free_run_takes(&command(6, 0), 7));
        assert!(
            free_run_takes(&command(7, done), 7),
            "the last command repeats its seq"
        );
        assert!(free_run_takes(&command(8, done), 7));
        // Lock-step, the robot waiting for the answer to state 9.
        assert!(lockstep_takes(&command(9, 0), 9));
        assert!(!lockstep_takes(&command(8, 0), 9));
        assert!(lockstep_takes(&command(8, done), 9));
    }

    #[test]
    fn a_hidden_object_is_flagged_lost_exactly_while_it_is_hidden() {
        let mut injector = Injector {
            faults: Faults {
                nan_at: Some(3),
                nan_cycles: 2,
                ..Faults::default()
            },
            rng: Rng::new(1),
            held: std::collections::VecDeque::new(),
        };
        let mut summary = ServeSummary::default();
        for cycle in 0..8 {
            let mut out = Vec::new();
            injector.outgoing(cycle, RobotState::ZERO, &mut summary, &mut out);
            let [s] = out[..] else {
                panic!("cycle {cycle}: {} states", out.len())
            };
            let hidden = (3..5).contains(&cycle);
            assert_eq!(
                s.flags & state_flags::OBJECT_LOST != 0,
                hidden,
                "cycle {cycle}"
            );
            assert_eq!(s.object_pose[0].is_nan(), hidden, "cycle {cycle}");
        }
        assert_eq!(summary.nan_states, 2);
    }

    fn injector(faults: Faults) -> Injector {
        Injector {
            rng: Rng::new(faults.seed),
            faults,
            held: std::collections::VecDeque::new(),
        }
    }

    /// A state whose every field is distinct, with `seq` = `cycle + 1`.
    fn marked(cycle: u64) -> RobotState {
        let mut s = RobotState::ZERO;
        s.seq = cycle + 1;
        s.object_pose = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
        s.tool_pose = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        s
    }

    #[test]
    fn sensor_noise_perturbs_only_the_object_position_and_yaw_with_its_sigma() {
        let sigma = 0.01;
        let mut inj = injector(Faults {
            seed: 3,
            noise: sigma,
            ..Faults::default()
        });
        let mut summary = ServeSummary::default();
        let n = 20_000;
        let mut sum = [0.0; 3];
        let mut sq = [0.0; 3];
        for cycle in 0..n {
            let mut out = Vec::new();
            let truth = marked(cycle);
            inj.outgoing(cycle, truth, &mut summary, &mut out);
            let [s] = out[..] else {
                panic!("one state per cycle")
            };
            for (k, i) in [0usize, 1, 5].into_iter().enumerate() {
                let e = s.object_pose[i] - truth.object_pose[i];
                sum[k] += e;
                sq[k] += e * e;
            }
            for i in [2usize, 3, 4] {
                assert_eq!(s.object_pose[i], truth.object_pose[i], "pose {i} changed");
            }
            assert_eq!(s.tool_pose, truth.tool_pose);
            assert_eq!(s.seq, truth.seq);
        }
        let n = n as f64;
        for k in 0..3 {
            let mean = sum[k] / n;
            let std = (sq[k] / n - mean * mean).sqrt();
            // Mean within 4 standard errors of 0; std within 4 % of sigma (its standard error is
            // sigma / sqrt(2 n) = 0.5 %).
            assert!(mean.abs() < 4.0 * sigma / n.sqrt(), "axis {k}: mean {mean}");
            assert!((std / sigma - 1.0).abs() < 0.04, "axis {k}: std {std}");
        }
    }

    #[test]
    fn dropped_and_delayed_states_come_at_their_rates_and_delays_arrive_in_order() {
        let (drop, delay, delay_cycles) = (0.1, 0.05, 3u32);
        let mut inj = injector(Faults {
            seed: 11,
            drop,
            delay,
            delay_cycles,
            ..Faults::default()
        });
        let mut summary = ServeSummary::default();
        let n = 20_000u64;
        let mut seen = Vec::new();
        for cycle in 0..n {
            let mut out = Vec::new();
            inj.outgoing(cycle, marked(cycle), &mut summary, &mut out);
            for s in &out {
                let sent = s.seq - 1;
                // On time, or exactly `delay_cycles` late.
                assert!(
                    sent == cycle || sent + u64::from(delay_cycles) == cycle,
                    "state of cycle {sent} published at {cycle}"
                );
                seen.push(s.seq);
            }
        }
        let rate = |k: u64, p: f64| {
            let f = k as f64 / n as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            assert!((f - p).abs() < 4.0 * se, "rate {f}, expected {p}");
        };
        rate(summary.dropped, drop);
        rate(summary.delayed, delay);
        // Every state is published once or never: dropped ones are gone, the rest arrive
        // (those delayed past the last cycle excepted).
        let mut unique = seen.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), seen.len(), "a state published twice");
        let published = n - summary.dropped;
        assert!(seen.len() as u64 <= published && seen.len() as u64 + 3 >= published);
    }
}
