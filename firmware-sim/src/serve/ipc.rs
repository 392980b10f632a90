//! The robot's end of the iceoryx2 protocol: publish states, subscribe to commands.

use iceoryx2::prelude::*;
use shared::wire::{Command, RobotState, service};

/// Why the iceoryx2 ports could not be set up or used.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// A name is not a valid iceoryx2 service name.
    #[error("'{0}' is not a valid iceoryx2 service name")]
    BadName(String),
    /// iceoryx2 refused (the message says which step).
    #[error("iceoryx2: {step}: {message}")]
    Ipc {
        /// What was being done.
        step: &'static str,
        /// iceoryx2's error.
        message: String,
    },
}

fn ipc_err(step: &'static str) -> impl Fn(&dyn core::fmt::Debug) -> IpcError {
    move |e| IpcError::Ipc {
        step,
        message: format!("{e:?}"),
    }
}

/// The ports of the robot side.
pub struct RobotPorts {
    /// The node (kept alive while the ports are).
    pub node: Node<ipc::Service>,
    state: iceoryx2::port::publisher::Publisher<ipc::Service, RobotState, ()>,
    command: iceoryx2::port::subscriber::Subscriber<ipc::Service, Command, ()>,
}

/// `<name>/<suffix>` as a service name.
pub fn service_name(name: &str, suffix: &str) -> Result<ServiceName, IpcError> {
    let full = format!("{name}/{suffix}");
    ServiceName::new(&full).map_err(|_| IpcError::BadName(full))
}

impl RobotPorts {
    /// Opens (or creates) the state and command services of robot `name`, first removing what
    /// processes that died without cleaning up (`kill -9`) left behind.
    pub fn open(name: &str) -> Result<RobotPorts, IpcError> {
        // iceoryx2 warns on stderr when it finds a dead node another process is already
        // cleaning up; errors still show. `IOX2_LOG_LEVEL` overrides.
        set_log_level_from_env_or(LogLevel::Error);
        let _ = Node::<ipc::Service>::try_cleanup_dead_nodes(Config::global_config());
        let node = NodeBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| ipc_err("create node")(&e))?;
        let state = node
            .service_builder(&service_name(name, service::STATE_SUFFIX)?)
            .publish_subscribe::<RobotState>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create()
            .map_err(|e| ipc_err("open state service")(&e))?
            .publisher_builder()
            .create()
            .map_err(|e| ipc_err("create state publisher")(&e))?;
        let command = node
            .service_builder(&service_name(name, service::COMMAND_SUFFIX)?)
            .publish_subscribe::<Command>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create()
            .map_err(|e| ipc_err("open command service")(&e))?
            .subscriber_builder()
            .create()
            .map_err(|e| ipc_err("create command subscriber")(&e))?;
        Ok(RobotPorts {
            node,
            state,
            command,
        })
    }

    /// Publishes a state.
    pub fn publish(&self, state: &RobotState) -> Result<(), IpcError> {
        self.state
            .send_copy(*state)
            .map(|_| ())
            .map_err(|e| ipc_err("publish state")(&e))
    }

    /// Drains the command buffer, calling `f` for every command in arrival order.
    pub fn drain_commands(&self, mut f: impl FnMut(&Command)) -> Result<(), IpcError> {
        loop {
            match self.command.receive() {
                Ok(Some(sample)) => f(&sample),
                Ok(None) => return Ok(()),
                Err(e) => return Err(ipc_err("receive command")(&e)),
            }
        }
    }
}
