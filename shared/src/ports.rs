//! Both ends of the iceoryx2 protocol (feature `ipc`): the robot publishes [`RobotState`] and
//! reads [`Command`]; the runtime reads states and publishes commands and [`Telemetry`];
//! observers read telemetry ([`TelemetryPorts`]) or states ([`StateWatch`]). The services are
//! `<prefix>/<suffix>` with the settings of [`crate::wire::service`], defined here once for
//! `runtime` and `firmware-sim` (and a bridge to a real robot) alike.
//!
//! Setup (`open`, `update_connections`) may allocate inside iceoryx2; sending and receiving do
//! not (iceoryx2 0.9.3, checked by `runtime/tests/ipc_allocations.rs`), except the first send
//! or receive after a peer appeared, which connects to it and allocates. Errors are values that
//! hold no heap memory: the step that failed and iceoryx2's own words, truncated to a fixed
//! length. Opening a service tries again, for at most 2 s, while another process is creating or
//! cleaning up the same one (`OPEN_RETRIES`).

use core::fmt::{self, Write};

use core::time::Duration;
use heapless::String;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};

use crate::wire::{Command, Perception, RobotState, Telemetry, service};

/// The longest service name, bytes (iceoryx2's own limit is larger).
pub const MAX_SERVICE_NAME: usize = 200;
/// How much of a refused name or of iceoryx2's error text a [`PortError`] keeps, bytes: enough
/// to recognise either, small enough that a `Result` stays cheap to return.
pub const MAX_DETAIL: usize = 96;

/// What failed while setting up or using the ports.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PortError {
    /// `<prefix>/<suffix>` is not a valid iceoryx2 service name (or longer than
    /// [`MAX_SERVICE_NAME`]).
    BadName {
        /// The name (truncated to [`MAX_DETAIL`] bytes).
        name: String<MAX_DETAIL>,
    },
    /// iceoryx2 refused a step.
    Ipc {
        /// What was being done, e.g. `"open state service"`.
        step: &'static str,
        /// iceoryx2's error, as its `Debug` prints it (truncated to [`MAX_DETAIL`] bytes).
        detail: String<MAX_DETAIL>,
    },
}

impl fmt::Display for PortError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PortError::BadName { name } => {
                write!(f, "'{name}' is not a valid iceoryx2 service name")
            }
            PortError::Ipc { step, detail } => write!(f, "iceoryx2: {step}: {detail}"),
        }
    }
}

impl core::error::Error for PortError {}

/// Writes as much of `args` as fits (a full buffer truncates instead of failing).
fn bounded<const N: usize>(args: fmt::Arguments<'_>) -> String<N> {
    struct Truncating<'a, const N: usize>(&'a mut String<N>);
    impl<const N: usize> Write for Truncating<'_, N> {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            for c in s.chars() {
                if self.0.push(c).is_err() {
                    break;
                }
            }
            Ok(())
        }
    }
    let mut s = String::new();
    let _ = Truncating(&mut s).write_fmt(args);
    s
}

fn failed<E: fmt::Debug>(step: &'static str) -> impl Fn(E) -> PortError {
    move |e| PortError::Ipc {
        step,
        detail: bounded(format_args!("{e:?}")),
    }
}

/// `<prefix>/<suffix>` as a service name.
pub fn service_name(prefix: &str, suffix: &str) -> Result<ServiceName, PortError> {
    let full: String<MAX_SERVICE_NAME> = bounded(format_args!("{prefix}/{suffix}"));
    let refused = || PortError::BadName {
        name: bounded(format_args!("{prefix}/{suffix}")),
    };
    if full.len() < prefix.len() + 1 + suffix.len() {
        return Err(refused());
    }
    ServiceName::new(&full).map_err(|_| refused())
}

/// A node for one process's ports, after removing what processes that died without cleaning up
/// (`kill -9`) left behind.
fn node() -> Result<Node<ipc::Service>, PortError> {
    // iceoryx2 warns on stderr when it finds a dead node another process is already cleaning
    // up; errors still show. `IOX2_LOG_LEVEL` overrides.
    set_log_level_from_env_or(LogLevel::Error);
    let _ = Node::<ipc::Service>::try_cleanup_dead_nodes(Config::global_config());
    NodeBuilder::new()
        .create::<ipc::Service>()
        .map_err(failed("create node"))
}

/// The publish-subscribe service `<prefix>/<suffix>` of `T`, opened or created.
fn open_service<T: core::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    prefix: &str,
    suffix: &str,
    step: &'static str,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>,
    PortError,
> {
    let name = service_name(prefix, suffix)?;
    let mut tries = 0;
    loop {
        let opened = node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create();
        match opened {
            Err(e) if in_flux(&e) && tries < OPEN_RETRIES => {
                tries += 1;
                // A signal while waiting ends the retries with the error at hand.
                if node.wait(OPEN_RETRY_WAIT).is_err() {
                    return Err(failed(step)(e));
                }
            }
            other => return other.map_err(failed(step)),
        }
    }
}

/// How often [`open_service`] tries again when another process is creating, cleaning up or
/// removing the same service, and how long it waits between tries: iceoryx2 retries such races
/// itself without waiting, which a process descheduled in the middle of creating the service
/// (tens of milliseconds on a loaded two-core VM) outlasts. 100 x 20 ms bounds it at 2 s.
const OPEN_RETRIES: u32 = 100;
/// See [`OPEN_RETRIES`].
const OPEN_RETRY_WAIT: Duration = Duration::from_millis(20);

/// Whether an open-or-create failure is another process's creation or clean-up of the same
/// service in progress (worth a retry), not a wrong configuration or a missing permission.
fn in_flux(e: &PublishSubscribeOpenOrCreateError) -> bool {
    use PublishSubscribeCreateError as C;
    use PublishSubscribeOpenError as O;
    use PublishSubscribeOpenOrCreateError as E;
    matches!(
        e,
        E::SystemInFlux
            | E::PublishSubscribeOpenError(
                O::DoesNotExist
                    | O::ServiceInCorruptedState
                    | O::IsMarkedForDestruction
                    | O::HangsInCreation
            )
            | E::PublishSubscribeCreateError(
                C::AlreadyExists
                    | C::ServiceInCorruptedState
                    | C::IsBeingCreatedByAnotherInstance
                    | C::HangsInCreation
            )
    )
}

fn publisher<T: core::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    prefix: &str,
    suffix: &str,
    what: (&'static str, &'static str),
) -> Result<Publisher<ipc::Service, T, ()>, PortError> {
    open_service::<T>(node, prefix, suffix, what.0)?
        .publisher_builder()
        .create()
        .map_err(failed(what.1))
}

fn subscriber<T: core::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    prefix: &str,
    suffix: &str,
    what: (&'static str, &'static str),
) -> Result<Subscriber<ipc::Service, T, ()>, PortError> {
    open_service::<T>(node, prefix, suffix, what.0)?
        .subscriber_builder()
        .create()
        .map_err(failed(what.1))
}

/// A subscriber to robot `prefix`'s states (the runtime's, or an observer's).
fn state_subscriber(
    node: &Node<ipc::Service>,
    prefix: &str,
) -> Result<Subscriber<ipc::Service, RobotState, ()>, PortError> {
    subscriber(
        node,
        prefix,
        service::STATE_SUFFIX,
        ("open state service", "create state subscriber"),
    )
}

/// Drains `states` and returns the newest state (by sequence number) in it.
fn newest_state(
    states: &Subscriber<ipc::Service, RobotState, ()>,
) -> Result<Option<RobotState>, PortError> {
    newest(states, |s| s.seq, "receive state")
}

/// Drains `samples` and returns the newest sample in it by `seq`.
fn newest<T: core::fmt::Debug + ZeroCopySend + Copy + 'static>(
    samples: &Subscriber<ipc::Service, T, ()>,
    seq: fn(&T) -> u64,
    step: &'static str,
) -> Result<Option<T>, PortError> {
    let mut newest: Option<T> = None;
    while let Some(s) = samples.receive().map_err(failed(step))? {
        if newest.is_none_or(|n| seq(&s) > seq(&n)) {
            newest = Some(*s);
        }
    }
    Ok(newest)
}

/// Whether SIGINT or SIGTERM has arrived, waiting `cycle` first (`Duration::ZERO`: just look).
/// Latched in `seen`: iceoryx2 reports a signal to one `Node::wait` only (it swaps the last
/// signal out), so a process that waits in more than one place would otherwise lose it.
fn stopped(node: &Node<ipc::Service>, seen: &core::cell::Cell<u32>, cycle: Duration) -> bool {
    if seen.get() == 0 {
        count_signal(node, seen, cycle);
    }
    seen.get() > 0
}

/// Waits `cycle` and counts a SIGINT or SIGTERM that arrived (signals between two looks count
/// once).
fn count_signal(node: &Node<ipc::Service>, seen: &core::cell::Cell<u32>, cycle: Duration) {
    if node.wait(cycle).is_err() {
        seen.set(seen.get().saturating_add(1));
    }
}

/// The robot's ports: states out, commands in.
pub struct RobotPorts {
    /// The node (kept alive while the ports are).
    pub node: Node<ipc::Service>,
    states: Publisher<ipc::Service, RobotState, ()>,
    commands: Subscriber<ipc::Service, Command, ()>,
    stop: core::cell::Cell<u32>,
}

impl RobotPorts {
    /// Opens (or creates) the state and command services of robot `prefix`.
    pub fn open(prefix: &str) -> Result<RobotPorts, PortError> {
        let node = node()?;
        let states = publisher(
            &node,
            prefix,
            service::STATE_SUFFIX,
            ("open state service", "create state publisher"),
        )?;
        let commands = subscriber(
            &node,
            prefix,
            service::COMMAND_SUFFIX,
            ("open command service", "create command subscriber"),
        )?;
        Ok(RobotPorts {
            node,
            states,
            commands,
            stop: core::cell::Cell::new(0),
        })
    }

    /// Whether SIGINT or SIGTERM has arrived (once it has, always), after waiting `cycle`.
    pub fn stop_requested(&self, cycle: Duration) -> bool {
        stopped(&self.node, &self.stop, cycle)
    }

    /// Publishes a state.
    pub fn publish(&self, state: &RobotState) -> Result<(), PortError> {
        self.states
            .send_copy(*state)
            .map(|_| ())
            .map_err(failed("publish state"))
    }

    /// Drains the command buffer, calling `f` for every command in arrival order.
    pub fn drain_commands(&self, mut f: impl FnMut(&Command)) -> Result<(), PortError> {
        while let Some(sample) = self.commands.receive().map_err(failed("receive command"))? {
            f(&sample);
        }
        Ok(())
    }
}

/// An observer's port: the runtime's telemetry in (`runtime monitor`, a lab dashboard).
pub struct TelemetryPorts {
    /// The node (kept alive while the port is).
    pub node: Node<ipc::Service>,
    telemetry: Subscriber<ipc::Service, Telemetry, ()>,
    stop: core::cell::Cell<u32>,
}

impl TelemetryPorts {
    /// Opens (or creates) the telemetry service of robot `prefix`.
    pub fn open(prefix: &str) -> Result<TelemetryPorts, PortError> {
        let node = node()?;
        let telemetry = subscriber(
            &node,
            prefix,
            service::TELEMETRY_SUFFIX,
            ("open telemetry service", "create telemetry subscriber"),
        )?;
        Ok(TelemetryPorts {
            node,
            telemetry,
            stop: core::cell::Cell::new(0),
        })
    }

    /// Whether SIGINT or SIGTERM has arrived (once it has, always), after waiting `cycle`.
    pub fn stop_requested(&self, cycle: Duration) -> bool {
        stopped(&self.node, &self.stop, cycle)
    }

    /// Drains the telemetry buffer, calling `f` for every message in arrival order.
    pub fn drain(&self, mut f: impl FnMut(&Telemetry)) -> Result<(), PortError> {
        while let Some(sample) = self
            .telemetry
            .receive()
            .map_err(failed("receive telemetry"))?
        {
            f(&sample);
        }
        Ok(())
    }
}

/// An observer's port: the robot's states in (a lab dashboard; the HIL tests, to act on what the
/// robot reports instead of on a guess of how long it takes).
pub struct StateWatch {
    /// The node (kept alive while the port is).
    pub node: Node<ipc::Service>,
    states: Subscriber<ipc::Service, RobotState, ()>,
}

impl StateWatch {
    /// Opens (or creates) the state service of robot `prefix`.
    pub fn open(prefix: &str) -> Result<StateWatch, PortError> {
        let node = node()?;
        let states = state_subscriber(&node, prefix)?;
        Ok(StateWatch { node, states })
    }

    /// Drains the state buffer and returns the newest state (by sequence number) in it.
    pub fn newest_state(&self) -> Result<Option<RobotState>, PortError> {
        newest_state(&self.states)
    }
}

/// Perception's port: what it sees of the scene out (`firmware-sim perceive`, a motion-capture
/// bridge).
pub struct PerceptionPorts {
    /// The node (kept alive while the port is).
    pub node: Node<ipc::Service>,
    samples: Publisher<ipc::Service, Perception, ()>,
    stop: core::cell::Cell<u32>,
}

impl PerceptionPorts {
    /// Opens (or creates) the perception service of robot `prefix`.
    pub fn open(prefix: &str) -> Result<PerceptionPorts, PortError> {
        let node = node()?;
        let samples = publisher(
            &node,
            prefix,
            service::PERCEPTION_SUFFIX,
            ("open perception service", "create perception publisher"),
        )?;
        Ok(PerceptionPorts {
            node,
            samples,
            stop: core::cell::Cell::new(0),
        })
    }

    /// Whether SIGINT or SIGTERM has arrived (once it has, always), after waiting `cycle`.
    pub fn stop_requested(&self, cycle: Duration) -> bool {
        stopped(&self.node, &self.stop, cycle)
    }

    /// Publishes a sample.
    pub fn publish(&self, sample: &Perception) -> Result<(), PortError> {
        self.samples
            .send_copy(*sample)
            .map(|_| ())
            .map_err(failed("publish perception"))
    }
}

/// The runtime's perception port on the FCI path, where the robot itself is reached through its
/// own interface: the newest sample of the scene.
pub struct FciPorts {
    /// The node (kept alive while the ports are).
    pub node: Node<ipc::Service>,
    samples: Subscriber<ipc::Service, Perception, ()>,
    stop: core::cell::Cell<u32>,
}

impl FciPorts {
    /// Opens (or creates) perception `perception`'s service.
    pub fn open(perception: &str) -> Result<FciPorts, PortError> {
        let node = node()?;
        let samples = subscriber(
            &node,
            perception,
            service::PERCEPTION_SUFFIX,
            ("open perception service", "create perception subscriber"),
        )?;
        Ok(FciPorts {
            node,
            samples,
            stop: core::cell::Cell::new(0),
        })
    }

    /// Whether SIGINT or SIGTERM has arrived (once it has, always); does not wait.
    pub fn stop_requested(&self) -> bool {
        stopped(&self.node, &self.stop, Duration::ZERO)
    }

    /// Connects to the perception publishers that exist now (see
    /// [`RuntimePorts::update_connections`]). Part of setup.
    pub fn update_connections(&self) -> Result<(), PortError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.samples
            .update_connections()
            .map_err(failed("connect perception subscriber"))
    }

    /// Drains the buffer and returns the newest perception sample (by sequence number) in it.
    pub fn newest_perception(&self) -> Result<Option<Perception>, PortError> {
        newest(&self.samples, |p| p.seq, "receive perception")
    }
}

/// Robot `prefix`'s telemetry service, the runtime's end (`runtime monitor` reads it). Its owner
/// is a thread beside the real-time one (`runtime::telemetry`): iceoryx2 connects a subscriber
/// that appears mid-run on the next send, and allocates doing it.
pub struct TelemetryPublisher {
    /// The node (kept alive while the port is).
    pub node: Node<ipc::Service>,
    telemetry: Publisher<ipc::Service, Telemetry, ()>,
}

impl TelemetryPublisher {
    /// Opens (or creates) robot `prefix`'s telemetry service.
    pub fn open(prefix: &str) -> Result<TelemetryPublisher, PortError> {
        let node = node()?;
        let telemetry = publisher(
            &node,
            prefix,
            service::TELEMETRY_SUFFIX,
            ("open telemetry service", "create telemetry publisher"),
        )?;
        Ok(TelemetryPublisher { node, telemetry })
    }

    /// Connects to the subscribers that exist now (a send does it too).
    pub fn update_connections(&self) -> Result<(), PortError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.telemetry
            .update_connections()
            .map_err(failed("connect telemetry publisher"))
    }

    /// Publishes telemetry.
    pub fn publish(&self, t: &Telemetry) -> Result<(), PortError> {
        self.telemetry
            .send_copy(*t)
            .map(|_| ())
            .map_err(failed("publish telemetry"))
    }
}

/// The runtime's ports: states in, commands out (telemetry goes out on [`TelemetryPublisher`]).
pub struct RuntimePorts {
    /// The node (kept alive while the ports are).
    pub node: Node<ipc::Service>,
    states: Subscriber<ipc::Service, RobotState, ()>,
    commands: Publisher<ipc::Service, Command, ()>,
    stop: core::cell::Cell<u32>,
}

impl RuntimePorts {
    /// Opens (or creates) the state and command services of robot `prefix`.
    pub fn open(prefix: &str) -> Result<RuntimePorts, PortError> {
        let node = node()?;
        let states = state_subscriber(&node, prefix)?;
        let commands = publisher(
            &node,
            prefix,
            service::COMMAND_SUFFIX,
            ("open command service", "create command publisher"),
        )?;
        Ok(RuntimePorts {
            node,
            states,
            commands,
            stop: core::cell::Cell::new(0),
        })
    }

    /// Whether SIGINT or SIGTERM has arrived (once it has, always), after waiting `cycle`.
    pub fn stop_requested(&self, cycle: Duration) -> bool {
        stopped(&self.node, &self.stop, cycle)
    }

    /// How many times SIGINT or SIGTERM has arrived so far, after waiting `cycle` (a second
    /// signal cuts a graceful end short).
    pub fn signals(&self, cycle: Duration) -> u32 {
        count_signal(&self.node, &self.stop, cycle);
        self.stop.get()
    }

    /// Connects every port to the peers that exist now (iceoryx2 otherwise does it lazily, and
    /// allocates, on the first send or receive after a peer appears). Part of setup.
    pub fn update_connections(&self) -> Result<(), PortError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.states
            .update_connections()
            .map_err(failed("connect state subscriber"))?;
        self.commands
            .update_connections()
            .map_err(failed("connect command publisher"))
    }

    /// Drains the state buffer and returns the newest state (by sequence number) in it.
    pub fn newest_state(&self) -> Result<Option<RobotState>, PortError> {
        newest_state(&self.states)
    }

    /// Publishes a command.
    pub fn publish(&self, c: &Command) -> Result<(), PortError> {
        self.commands
            .send_copy(*c)
            .map(|_| ())
            .map_err(failed("publish command"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_or_overlong_service_name_is_refused_with_the_name() {
        // iceoryx2 refuses names with its own URL prefix.
        let e = service_name("iox2://robot", "x").err();
        assert!(matches!(e, Some(PortError::BadName { .. })), "{e:?}");
        let long = [b'a'; MAX_SERVICE_NAME];
        let long = core::str::from_utf8(&long).unwrap();
        match service_name(long, "robot_state") {
            Err(PortError::BadName { name }) => assert_eq!(name.len(), MAX_DETAIL),
            other => panic!("{:?}", other.map(|_| ())),
        }
        assert!(service_name("cagecoopt/robot", service::STATE_SUFFIX).is_ok());
    }

    #[test]
    fn error_details_are_truncated_not_lost() {
        let s: String<8> = bounded(format_args!("{}", "0123456789"));
        assert_eq!(s.as_str(), "01234567");
    }
}
