//! `runtime monitor`: the runtime's telemetry as a lab engineer watches it, one line per message
//! (text or JSON), from any process on the machine; never in the control loop's way.

use std::io::Write;
use std::time::{Duration, Instant};

use shared::control::Mode;
use shared::ports::{PortError, TelemetryPorts};
use shared::wire::{Telemetry, telemetry_events};

/// Why watching stopped early.
#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Ipc(#[from] PortError),
    /// No telemetry came.
    #[error(
        "no telemetry on '{service}' for {waited:?}: is `runtime run` running on that service?"
    )]
    Silent {
        /// Service prefix.
        service: String,
        /// How long it waited.
        waited: Duration,
    },
}

/// The controller mode a telemetry `state` code names.
pub fn mode_name(code: u32) -> &'static str {
    match code {
        c if c == Mode::Waiting as u32 => "waiting",
        c if c == Mode::Running as u32 => "running",
        c if c == Mode::SafeStop as u32 => "safe-stop",
        c if c == Mode::Finishing as u32 => "finishing",
        _ => "unknown",
    }
}

/// The names of the [`telemetry_events`] bits set in `events`.
pub fn event_names(events: u32) -> Vec<&'static str> {
    [
        (telemetry_events::CAGE_BREAK, "cage-break"),
        (telemetry_events::STALE_STATE, "stale-state"),
        (telemetry_events::NON_FINITE_STATE, "non-finite-state"),
        (telemetry_events::DEADLINE_MISS, "deadline-miss"),
        (telemetry_events::OBJECT_LOST, "object-lost"),
    ]
    .into_iter()
    .filter(|(bit, _)| events & bit != 0)
    .map(|(_, name)| name)
    .collect()
}

/// One message as a JSON object.
pub fn json(t: &Telemetry) -> serde_json::Value {
    serde_json::json!({
        "seq": t.seq,
        "stamp_ns": t.stamp_ns,
        "cycles": t.cycles,
        "mode": mode_name(t.state),
        "events": event_names(t.events),
        "min_escape_energy": t.min_escape_energy,
        "action": t.action,
        "stale_cycles": t.stale_cycles,
        "safe_stops": t.safe_stops,
        "command_success_rate": t.command_success_rate,
        "compute_ns": {"p50": t.compute_p50_ns, "p99": t.compute_p99_ns, "max": t.compute_max_ns},
    })
}

/// One message as a line of text.
pub fn describe(t: &Telemetry) -> String {
    let events = event_names(t.events);
    format!(
        "#{} cycle {}: {}, MEE {:.4} J, {} stale, {} safe stops, command success {:.3}, compute p50 {:.1} us p99 {:.1} us max {:.1} us{}",
        t.seq,
        t.cycles,
        mode_name(t.state),
        t.min_escape_energy,
        t.stale_cycles,
        t.safe_stops,
        t.command_success_rate,
        f64::from(t.compute_p50_ns) / 1000.0,
        f64::from(t.compute_p99_ns) / 1000.0,
        f64::from(t.compute_max_ns) / 1000.0,
        if events.is_empty() {
            String::new()
        } else {
            format!("; events: {}", events.join(", "))
        }
    )
}

/// Prints the telemetry of `service` to `out` until `count` messages (when given), a signal, or
/// `timeout` without a message. Returns the messages printed.
pub fn watch(
    service: &str,
    count: Option<u64>,
    timeout: Duration,
    as_json: bool,
    out: &mut impl Write,
) -> Result<u64, MonitorError> {
    let ports = TelemetryPorts::open(service)?;
    let mut seen = 0u64;
    let mut last = Instant::now();
    while count.is_none_or(|n| seen < n) {
        if ports.stop_requested(Duration::from_millis(5)) {
            break;
        }
        ports.drain(|t| {
            if count.is_none_or(|n| seen < n) {
                let line = if as_json {
                    json(t).to_string()
                } else {
                    describe(t)
                };
                let _ = writeln!(out, "{line}");
                seen += 1;
                last = Instant::now();
            }
        })?;
        if last.elapsed() >= timeout {
            return Err(MonitorError::Silent {
                service: service.to_string(),
                waited: timeout,
            });
        }
    }
    let _ = out.flush();
    Ok(seen)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mode_and_event_has_its_name() {
        let names: Vec<_> = (0..4).map(mode_name).collect();
        assert_eq!(names, ["waiting", "running", "safe-stop", "finishing"]);
        assert_eq!(mode_name(99), "unknown");
        assert_eq!(
            event_names(telemetry_events::CAGE_BREAK | telemetry_events::OBJECT_LOST),
            ["cage-break", "object-lost"]
        );
        let all = telemetry_events::CAGE_BREAK
            | telemetry_events::STALE_STATE
            | telemetry_events::NON_FINITE_STATE
            | telemetry_events::DEADLINE_MISS
            | telemetry_events::OBJECT_LOST;
        assert_eq!(event_names(all).len(), 5);
        assert!(event_names(0).is_empty());
    }
}
