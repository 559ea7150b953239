//! The iceoryx2 basics every part of the runtime shares: the service flavour, this process's
//! node, and the transport's errors, which keep iceoryx2's own error as their source.

use iceoryx2::prelude::*;

/// The iceoryx2 service flavour: between processes.
pub type Svc = ipc::Service;

/// An iceoryx2 error, as the library reported it.
pub type IpcError = Box<dyn std::error::Error + Send + Sync>;

/// Why a transport operation failed: which operation, on what, and iceoryx2's own error.
#[derive(Debug, thiserror::Error)]
pub enum ChannelError {
    /// The process's iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node {name}: {source}")]
    Node {
        /// The node's name.
        name: String,
        /// iceoryx2's reason.
        source: IpcError,
    },
    /// An operation on a service failed.
    #[error("iceoryx2 service {service}: cannot {operation}: {source}")]
    Service {
        /// The service's full name.
        service: String,
        /// What was tried ("open the service", "send", "receive"...).
        operation: &'static str,
        /// iceoryx2's reason.
        source: IpcError,
    },
}

/// A [`ChannelError::Service`] for `operation` on `service`.
pub fn service_error<E: std::error::Error + Send + Sync + 'static>(
    service: &str,
    operation: &'static str,
) -> impl FnOnce(E) -> ChannelError {
    move |e| ChannelError::Service {
        service: service.to_string(),
        operation,
        source: Box::new(e),
    }
}

/// The node of this process.
pub fn node(name: &str) -> Result<Node<Svc>, ChannelError> {
    set_log_level_from_env_or(LogLevel::Fatal);
    let fail = |e: IpcError| ChannelError::Node {
        name: name.to_string(),
        source: e,
    };
    NodeBuilder::new()
        .name(&NodeName::new(name).map_err(|e| fail(Box::new(e)))?)
        .config(&Config::default())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| fail(Box::new(e)))
}

/// The full name of a run's service.
pub fn service_name(prefix: &str, name: &str) -> String {
    format!("{prefix}/{name}")
}
