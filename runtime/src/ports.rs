//! The runtime's end of the iceoryx2 protocol: subscribe to states, publish commands and
//! telemetry, with the service settings of `shared::wire::service`.

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use shared::wire::{Command, RobotState, Telemetry, service};

/// iceoryx2 refused a step.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2: {step}: {message}")]
pub struct IpcError {
    /// What was being done.
    pub step: &'static str,
    /// iceoryx2's error.
    pub message: String,
}

fn err<E: core::fmt::Debug>(step: &'static str) -> impl Fn(E) -> IpcError {
    move |e| IpcError {
        step,
        message: format!("{e:?}"),
    }
}

/// The runtime's ports.
pub struct RuntimePorts {
    /// The node.
    pub node: Node<ipc::Service>,
    states: Subscriber<ipc::Service, RobotState, ()>,
    commands: Publisher<ipc::Service, Command, ()>,
    telemetry: Publisher<ipc::Service, Telemetry, ()>,
}

fn name(prefix: &str, suffix: &str) -> Result<ServiceName, IpcError> {
    let full = format!("{prefix}/{suffix}");
    ServiceName::new(&full).map_err(|e| IpcError {
        step: "service name",
        message: format!("'{full}': {e:?}"),
    })
}

impl RuntimePorts {
    /// Opens (or creates) the services of robot `prefix`, after removing what dead processes left.
    pub fn open(prefix: &str) -> Result<RuntimePorts, IpcError> {
        set_log_level_from_env_or(LogLevel::Error);
        let _ = Node::<ipc::Service>::try_cleanup_dead_nodes(Config::global_config());
        let node = NodeBuilder::new()
            .create::<ipc::Service>()
            .map_err(err("create node"))?;
        let states = node
            .service_builder(&name(prefix, service::STATE_SUFFIX)?)
            .publish_subscribe::<RobotState>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create()
            .map_err(err("open state service"))?
            .subscriber_builder()
            .create()
            .map_err(err("create state subscriber"))?;
        let commands = node
            .service_builder(&name(prefix, service::COMMAND_SUFFIX)?)
            .publish_subscribe::<Command>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create()
            .map_err(err("open command service"))?
            .publisher_builder()
            .create()
            .map_err(err("create command publisher"))?;
        let telemetry = node
            .service_builder(&name(prefix, service::TELEMETRY_SUFFIX)?)
            .publish_subscribe::<Telemetry>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create()
            .map_err(err("open telemetry service"))?
            .publisher_builder()
            .create()
            .map_err(err("create telemetry publisher"))?;
        Ok(RuntimePorts {
            node,
            states,
            commands,
            telemetry,
        })
    }

    /// Connects every port to the peers that exist now (iceoryx2 otherwise does it lazily, and
    /// allocates, on the first send or receive after a peer appears). Part of setup.
    pub fn update_connections(&self) -> Result<(), IpcError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.states
            .update_connections()
            .map_err(err("connect state subscriber"))?;
        self.commands
            .update_connections()
            .map_err(err("connect command publisher"))?;
        self.telemetry
            .update_connections()
            .map_err(err("connect telemetry publisher"))
    }

    /// Drains the state buffer and returns the newest state (by sequence number) in it.
    pub fn newest_state(&self) -> Result<Option<RobotState>, IpcError> {
        let mut newest: Option<RobotState> = None;
        while let Some(s) = self.states.receive().map_err(err("receive state"))? {
            if newest.is_none_or(|n| s.seq > n.seq) {
                newest = Some(*s);
            }
        }
        Ok(newest)
    }

    /// Publishes a command.
    pub fn publish(&self, c: &Command) -> Result<(), IpcError> {
        self.commands
            .send_copy(*c)
            .map(|_| ())
            .map_err(err("publish command"))
    }

    /// Publishes telemetry.
    pub fn publish_telemetry(&self, t: &Telemetry) -> Result<(), IpcError> {
        self.telemetry
            .send_copy(*t)
            .map(|_| ())
            .map_err(err("publish telemetry"))
    }
}
