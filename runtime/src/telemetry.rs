//! Telemetry, off the real-time thread. The 1 kHz loop (or the FCI callback) builds each message
//! and hands it to a triple buffer: wait-free, no allocation, lock or system call. A thread of
//! its own owns the iceoryx2 publisher and sends what it finds there. iceoryx2 connects a
//! subscriber that appears mid-run (`runtime monitor`, started while the arm moves) on the next
//! send, opening its shared memory and allocating: that now happens on this thread, never in a
//! control cycle. The thread runs under the ordinary scheduler even when the loop's is
//! SCHED_FIFO (`--fifo`), so it only ever takes the time the loop leaves.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use shared::control::Controller;
use shared::ports::{PortError, TelemetryPublisher};
use shared::wire::{Command, Telemetry};
use triple_buffer::{Input, triple_buffer};

use crate::histogram::Histogram;

/// How often the publishing thread looks for a new message (one comes every 100 ms).
const POLL: Duration = Duration::from_millis(5);

/// What failed on the way out.
#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    /// iceoryx2 failed: opening the service, connecting or sending (boxed: it carries
    /// fixed-capacity strings).
    #[error("telemetry: {0}")]
    Ipc(Box<PortError>),
    /// The thread could not be started.
    #[error("telemetry: starting its thread: {0}")]
    Spawn(std::io::Error),
    /// The thread could not leave the real-time scheduling it inherited.
    #[error("telemetry: {0}")]
    Scheduling(String),
    /// The thread panicked.
    #[error("telemetry: its thread panicked")]
    Panicked,
}

impl From<PortError> for TelemetryError {
    fn from(e: PortError) -> TelemetryError {
        TelemetryError::Ipc(Box::new(e))
    }
}

/// A telemetry message: the controller's mode, counters and events since the last message
/// (taken from it), the last command's action, the command success rate and the compute times.
pub fn message(
    seq: u64,
    stamp_ns: u64,
    controller: &mut Controller<'_>,
    cmd: &Command,
    command_success_rate: f64,
    compute: &Histogram,
) -> Telemetry {
    let c = controller.counters();
    Telemetry {
        seq,
        stamp_ns,
        cycles: c.cycles,
        state: controller.mode() as u32,
        events: controller.take_events(),
        min_escape_energy: controller.min_escape_energy(),
        action: cmd.velocity,
        stale_cycles: c.stale,
        safe_stops: c.safe_stops,
        command_success_rate: command_success_rate as f32,
        compute_p50_ns: compute.quantile(0.5) as u32,
        compute_p99_ns: compute.quantile(0.99) as u32,
        compute_max_ns: compute.max() as u32,
        reserved: 0,
    }
}

/// The real-time end: hands messages to the publishing thread.
pub struct TelemetrySender {
    input: Input<Telemetry>,
    /// The events of the last message handed over.
    last_events: u32,
}

impl TelemetrySender {
    /// Hands `t` over. A message the thread has not taken yet is replaced by `t`, and its events
    /// carry over into `t`'s: no event is lost (one the thread takes as `t` comes may show in two
    /// messages). Never allocates, locks or waits.
    pub fn send(&mut self, mut t: Telemetry) {
        if !self.input.consumed() {
            t.events |= self.last_events;
        }
        self.last_events = t.events;
        self.input.write(t);
    }
}

/// The publishing thread; dropping it ends it as [`TelemetryThread::finish`] does.
pub struct TelemetryThread {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<Result<u64, TelemetryError>>>,
}

impl TelemetryThread {
    /// Opens robot `prefix`'s telemetry service on a new thread and returns the real-time end.
    /// An error opening the service is returned here, before anything moves.
    pub fn spawn(prefix: &str) -> Result<(TelemetrySender, TelemetryThread), TelemetryError> {
        let (input, mut output) = triple_buffer(&Telemetry::ZERO);
        let (opened_tx, opened) = std::sync::mpsc::sync_channel(1);
        let stop = Arc::new(AtomicBool::new(false));
        let stopping = Arc::clone(&stop);
        let prefix = prefix.to_owned();
        let handle = std::thread::Builder::new()
            .name("telemetry".into())
            .spawn(move || {
                // Below the loop, never beside it: a thread inherits `--fifo`'s SCHED_FIFO.
                if let Err(e) = crate::os::ordinary_scheduling() {
                    let _ = opened_tx.send(Some(TelemetryError::Scheduling(e)));
                    return Ok(0);
                }
                // The node is not `Send`: the port is made where it is used.
                let port = TelemetryPublisher::open(&prefix);
                let _ = opened_tx.send(port.as_ref().err().map(|e| e.clone().into()));
                let port = port?;
                let mut sent = 0u64;
                loop {
                    // The stop flag is read before the buffer, so the last message handed
                    // over before `finish` is still sent.
                    let last = stopping.load(Ordering::Acquire);
                    port.update_connections()?;
                    if output.update() {
                        port.publish(output.output_buffer())?;
                        sent += 1;
                    }
                    if last {
                        return Ok(sent);
                    }
                    std::thread::sleep(POLL);
                }
            })
            .map_err(TelemetryError::Spawn)?;
        let thread = TelemetryThread {
            stop,
            handle: Some(handle),
        };
        match opened.recv() {
            Ok(None) => Ok((
                TelemetrySender {
                    input,
                    last_events: 0,
                },
                thread,
            )),
            Ok(Some(e)) => {
                let _ = thread.finish();
                Err(e)
            }
            Err(_) => Err(thread.finish().err().unwrap_or(TelemetryError::Panicked)),
        }
    }

    /// Sends the last message handed over and ends the thread: the number of messages sent, or
    /// what stopped it (telemetry is for watching: a failure does not stop the arm, and is
    /// reported here, once the run is over).
    pub fn finish(mut self) -> Result<u64, TelemetryError> {
        self.end()
    }

    fn end(&mut self) -> Result<u64, TelemetryError> {
        self.stop.store(true, Ordering::Release);
        match self.handle.take() {
            Some(h) => h.join().map_err(|_| TelemetryError::Panicked)?,
            None => Ok(0),
        }
    }
}

impl Drop for TelemetryThread {
    fn drop(&mut self) {
        let _ = self.end();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scheduling policies of this process's threads named `name`.
    fn policies(name: &str) -> Vec<i32> {
        let mut out = vec![];
        for task in std::fs::read_dir("/proc/self/task").unwrap().flatten() {
            let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
            let tid: i32 = task.file_name().to_string_lossy().parse().unwrap();
            if comm.trim_end() == name {
                // SAFETY: no pointers.
                out.push(unsafe { libc::sched_getscheduler(tid) });
            }
        }
        out
    }

    #[test]
    fn the_telemetry_thread_runs_below_a_sched_fifo_loop() {
        // A thread of its own plays the loop, so no other test inherits SCHED_FIFO.
        std::thread::spawn(|| {
            if let Err(e) = crate::os::set_fifo(1) {
                eprintln!("skipped (the premise needs SCHED_FIFO): {e}");
                return;
            }
            let name = format!("cagecoopt-test/telemetry-sched-{}", std::process::id());
            let (_out, publishing) = TelemetryThread::spawn(&name).unwrap();
            let seen = policies("telemetry");
            publishing.finish().unwrap();
            // SAFETY: no pointers.
            assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_FIFO);
            assert!(!seen.is_empty(), "no thread named telemetry");
            assert!(seen.iter().all(|&p| p == libc::SCHED_OTHER), "{seen:?}");
        })
        .join()
        .unwrap();
    }
}
