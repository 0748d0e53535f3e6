//! iceoryx2 link between two processes: one publish-subscribe service per
//! message and one event service per direction to wake the receiver, all
//! under `rehab/<namespace>/`, so two robots on one machine never cross:
//!
//! | service | pattern | writer | reader |
//! |---|---|---|---|
//! | `rehab/<ns>/joint_state` | publish-subscribe [`JointState`] | plant | executive, checker |
//! | `rehab/<ns>/joint_command` | publish-subscribe [`JointCommand`] | executive, checker | plant |
//! | `rehab/<ns>/state_ready` | event | plant | executive |
//! | `rehab/<ns>/command_ready` | event | executive | plant |
//!
//! Each side first removes the stale resources of dead nodes (a killed
//! peer's), so a restarted process reconnects. Buffers overwrite their
//! oldest sample when full (`safe overflow`): a slow reader sees a gap in
//! the sequence numbers, never a blocked writer. iceoryx2's own signal
//! handling is disabled: the processes handle SIGINT themselves.
//!
//! Ports of `ipc::Service` are not `Send`: each end lives on the thread
//! that created it.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::{ConnectError, ExecutiveIo, PlantIo, ReceiveError, SendError};
use crate::msg::{JointCommand, JointState};

/// Default robot namespace.
pub const DEFAULT_NAMESPACE: &str = "atalante";
/// Samples buffered per subscriber.
pub const BUFFER_SIZE: usize = 8;
/// Largest number of writers of one message (a restarted peer may overlap
/// its stale predecessor for a moment).
pub const MAX_PUBLISHERS: usize = 2;
/// Largest number of readers of one message (the peer and a checker).
pub const MAX_SUBSCRIBERS: usize = 4;

/// The four service names of one robot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    /// Publish-subscribe of [`JointState`].
    pub joint_state: String,
    /// Publish-subscribe of [`JointCommand`].
    pub joint_command: String,
    /// Event: a state was published.
    pub state_ready: String,
    /// Event: a command was published.
    pub command_ready: String,
}

impl ServiceNames {
    /// The names under `rehab/<namespace>/`. A namespace is 1 to 64
    /// characters of `[A-Za-z0-9_-]`.
    pub fn new(namespace: &str) -> Result<Self, ConnectError> {
        let ok = !namespace.is_empty()
            && namespace.len() <= 64
            && namespace
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            return Err(ConnectError::InvalidName(format!(
                "namespace {namespace:?}: expected 1-64 characters of [A-Za-z0-9_-]"
            )));
        }
        let name = |s: &str| format!("rehab/{namespace}/{s}");
        Ok(Self {
            joint_state: name("joint_state"),
            joint_command: name("joint_command"),
            state_ready: name("state_ready"),
            command_ready: name("command_ready"),
        })
    }
}

/// Sets iceoryx2's own log to errors only, for the whole process. By
/// default it warns on stderr that no configuration file was found and its
/// defaults are used, which is what the project wants.
pub fn log_errors_only() {
    set_log_level(LogLevel::Error);
}

fn service_name(name: &str) -> Result<ServiceName, ConnectError> {
    ServiceName::new(name).map_err(|e| ConnectError::InvalidName(format!("{name}: {e:?}")))
}

fn node(name: &str) -> Result<Node<ipc::Service>, ConnectError> {
    let node_name = NodeName::new(name).map_err(|e| ConnectError::InvalidName(format!("{e:?}")))?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ConnectError::Node(format!("{e:?}")))?;
    // A killed peer leaves its node, ports and shared memory behind; they
    // are removed here, before the services are opened.
    let _ = node.try_cleanup_dead_nodes();
    Ok(node)
}

struct Services {
    state: PubSub<JointState>,
    command: PubSub<JointCommand>,
    state_ready: EventFactory,
    command_ready: EventFactory,
}

fn pub_sub<T: Copy + core::fmt::Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<PubSub<T>, ConnectError> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .history_size(0)
        .subscriber_max_buffer_size(BUFFER_SIZE)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| ConnectError::Service(format!("{name}: {e:?}")))
}

fn event(node: &Node<ipc::Service>, name: &str) -> Result<EventFactory, ConnectError> {
    node.service_builder(&service_name(name)?)
        .event()
        .open_or_create()
        .map_err(|e| ConnectError::Service(format!("{name}: {e:?}")))
}

fn services(node: &Node<ipc::Service>, names: &ServiceNames) -> Result<Services, ConnectError> {
    let state = pub_sub(node, &names.joint_state)?;
    let command = pub_sub(node, &names.joint_command)?;
    let state_ready = event(node, &names.state_ready)?;
    let command_ready = event(node, &names.command_ready)?;
    Ok(Services {
        state,
        command,
        state_ready,
        command_ready,
    })
}

fn port(e: &dyn core::fmt::Debug) -> ConnectError {
    ConnectError::Port(format!("{e:?}"))
}

/// Blocks until `listener`'s socket is readable or `timeout` passes, with
/// `ppoll`'s nanosecond timeout. iceoryx2's own `Listener::timed_wait`
/// relies on the socket's receive timeout, which the kernel rounds up to
/// its scheduler tick (4 ms at 250 Hz, measured here as a 5 ms overshoot):
/// too coarse for a 2 ms deadline.
fn wait_readable(listener: &Listener<ipc::Service>, timeout: Duration) -> Result<(), ReceiveError> {
    // SAFETY: the descriptor stays open as long as `listener`, which
    // outlives this call; it is only polled, never closed or read here.
    let fd = unsafe { listener.file_descriptor().native_handle() };
    let mut pfd = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let ts = libc::timespec {
        tv_sec: libc::time_t::try_from(timeout.as_secs()).unwrap_or(libc::time_t::MAX),
        tv_nsec: libc::c_long::from(timeout.subsec_nanos() as i32),
    };
    // SAFETY: one valid pollfd, a valid timespec, no signal mask.
    let r = unsafe { libc::ppoll(&mut pfd, 1, &ts, core::ptr::null()) };
    if r < 0 {
        let err = std::io::Error::last_os_error();
        if err.kind() != std::io::ErrorKind::Interrupted {
            return Err(ReceiveError::Transport(format!("ppoll: {err}")));
        }
    }
    Ok(())
}

/// Waits on `listener` until `take` yields a value or `timeout` passes.
fn wait_for<T>(
    listener: &Listener<ipc::Service>,
    timeout: Duration,
    mut take: impl FnMut() -> Result<Option<T>, ReceiveError>,
) -> Result<Option<T>, ReceiveError> {
    if let Some(v) = take()? {
        return Ok(Some(v));
    }
    if timeout.is_zero() {
        return Ok(None);
    }
    let deadline = Instant::now() + timeout;
    loop {
        let now = Instant::now();
        if now >= deadline {
            return Ok(None);
        }
        wait_readable(listener, deadline - now)?;
        listener
            .try_wait(|_| {})
            .map_err(|e| ReceiveError::Transport(format!("{e:?}")))?;
        if let Some(v) = take()? {
            return Ok(Some(v));
        }
    }
}

fn take<T: Copy + core::fmt::Debug + ZeroCopySend>(
    sub: &Subscriber<ipc::Service, T, ()>,
) -> Result<Option<T>, ReceiveError> {
    match sub.receive() {
        Ok(Some(sample)) => Ok(Some(*sample.payload())),
        Ok(None) => Ok(None),
        Err(e) => Err(ReceiveError::Transport(format!("{e:?}"))),
    }
}

fn publish<T: Copy + core::fmt::Debug + ZeroCopySend>(
    publisher: &Publisher<ipc::Service, T, ()>,
    notifier: &Notifier<ipc::Service>,
    value: &T,
) -> Result<(), SendError> {
    let sample = publisher
        .loan_uninit()
        .map_err(|e| SendError::Loan(format!("{e:?}")))?;
    sample
        .write_payload(*value)
        .send()
        .map_err(|e| SendError::Transport(format!("{e:?}")))?;
    notifier
        .notify()
        .map_err(|e| SendError::Transport(format!("{e:?}")))?;
    Ok(())
}

type PubSub<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

fn subscriber<T: Copy + core::fmt::Debug + ZeroCopySend>(
    factory: &PubSub<T>,
) -> Result<Subscriber<ipc::Service, T, ()>, ConnectError> {
    factory
        .subscriber_builder()
        .buffer_size(BUFFER_SIZE)
        .create()
        .map_err(|e| port(&e))
}

fn publisher<T: Copy + core::fmt::Debug + ZeroCopySend>(
    factory: &PubSub<T>,
) -> Result<Publisher<ipc::Service, T, ()>, ConnectError> {
    factory.publisher_builder().create().map_err(|e| port(&e))
}

fn listener(factory: &EventFactory) -> Result<Listener<ipc::Service>, ConnectError> {
    factory.listener_builder().create().map_err(|e| port(&e))
}

fn notifier(factory: &EventFactory) -> Result<Notifier<ipc::Service>, ConnectError> {
    factory.notifier_builder().create().map_err(|e| port(&e))
}

/// The executive's end: subscribes to states, publishes commands.
pub struct IpcExecutive {
    // Field order is drop order: ports before the node.
    states: Subscriber<ipc::Service, JointState, ()>,
    commands: Publisher<ipc::Service, JointCommand, ()>,
    state_ready: Listener<ipc::Service>,
    command_ready: Notifier<ipc::Service>,
    services: Services,
    node: Node<ipc::Service>,
}

impl IpcExecutive {
    /// Connects to (or creates) the services of `namespace`, as node
    /// `node_name` (e.g. `rehab-exec`).
    pub fn connect(namespace: &str, node_name: &str) -> Result<Self, ConnectError> {
        let names = ServiceNames::new(namespace)?;
        let node = node(node_name)?;
        let services = services(&node, &names)?;
        Ok(Self {
            states: subscriber(&services.state)?,
            commands: publisher(&services.command)?,
            state_ready: listener(&services.state_ready)?,
            command_ready: notifier(&services.command_ready)?,
            services,
            node,
        })
    }
}

impl ExecutiveIo for IpcExecutive {
    fn receive_state(&mut self, timeout: Duration) -> Result<Option<JointState>, ReceiveError> {
        let states = &self.states;
        wait_for(&self.state_ready, timeout, || take(states))
    }
    fn send_command(&mut self, command: &JointCommand) -> Result<(), SendError> {
        publish(&self.commands, &self.command_ready, command)
    }
    /// Whether another live process is attached to the state service.
    /// iceoryx2 tells a dead node from a live one by its monitor lock,
    /// which the kernel releases when the process dies, so a SIGKILLed
    /// plant shows as dead at once (checked here in well under a
    /// millisecond). Removing its stale resources takes several
    /// milliseconds, so it is left to the next node created, not done on
    /// the clock. A checker or a second subscriber also counts as present:
    /// the contract allows one plant per namespace.
    fn plant_present(&mut self) -> bool {
        use iceoryx2::node::NodeView;
        let own = *self.node.id();
        let mut present = false;
        let _ = self.services.state.nodes(|state| {
            if let NodeState::Alive(view) = &state {
                if *view.id() != own {
                    present = true;
                    return CallbackProgression::Stop;
                }
            }
            CallbackProgression::Continue
        });
        present
    }
}

/// The plant's end: publishes states, subscribes to commands.
pub struct IpcPlant {
    states: Publisher<ipc::Service, JointState, ()>,
    commands: Subscriber<ipc::Service, JointCommand, ()>,
    command_ready: Listener<ipc::Service>,
    state_ready: Notifier<ipc::Service>,
    _services: Services,
    _node: Node<ipc::Service>,
}

impl IpcPlant {
    /// Connects to (or creates) the services of `namespace`, as node
    /// `node_name` (e.g. `rehab-sim`).
    pub fn connect(namespace: &str, node_name: &str) -> Result<Self, ConnectError> {
        let names = ServiceNames::new(namespace)?;
        let node = node(node_name)?;
        let services = services(&node, &names)?;
        Ok(Self {
            states: publisher(&services.state)?,
            commands: subscriber(&services.command)?,
            command_ready: listener(&services.command_ready)?,
            state_ready: notifier(&services.state_ready)?,
            _services: services,
            _node: node,
        })
    }
}

impl PlantIo for IpcPlant {
    fn publish_state(&mut self, state: &JointState) -> Result<(), SendError> {
        publish(&self.states, &self.state_ready, state)
    }
    fn receive_command(&mut self, timeout: Duration) -> Result<Option<JointCommand>, ReceiveError> {
        let commands = &self.commands;
        wait_for(&self.command_ready, timeout, || take(commands))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::Mode;

    #[test]
    fn namespaces_are_checked() {
        assert!(ServiceNames::new("atalante-2").is_ok());
        for bad in ["", "a/b", "x y", &"n".repeat(65)] {
            assert!(matches!(
                ServiceNames::new(bad),
                Err(ConnectError::InvalidName(_))
            ));
        }
        assert_eq!(
            ServiceNames::new("r1").unwrap().joint_state,
            "rehab/r1/joint_state"
        );
    }

    #[test]
    fn both_ends_in_one_process_exchange_messages() {
        let ns = format!("unit-{}", std::process::id());
        let mut plant = IpcPlant::connect(&ns, "unit-plant").unwrap();
        let mut exec = IpcExecutive::connect(&ns, "unit-exec").unwrap();
        let state = JointState {
            sequence: 7,
            ..JointState::default()
        };
        plant.publish_state(&state).unwrap();
        let got = exec
            .receive_state(Duration::from_millis(100))
            .unwrap()
            .unwrap();
        assert_eq!(got.sequence, 7);
        exec.send_command(&JointCommand::passive(7, Mode::Hold))
            .unwrap();
        let cmd = plant
            .receive_command(Duration::from_millis(100))
            .unwrap()
            .unwrap();
        assert_eq!((cmd.state_sequence, cmd.mode), (7, Mode::Hold.code()));
        assert!(exec
            .receive_state(Duration::from_millis(2))
            .unwrap()
            .is_none());
    }

    #[test]
    fn namespaces_do_not_cross() {
        let pid = std::process::id();
        let mut plant_a = IpcPlant::connect(&format!("a-{pid}"), "unit-plant-a").unwrap();
        let mut exec_b = IpcExecutive::connect(&format!("b-{pid}"), "unit-exec-b").unwrap();
        plant_a
            .publish_state(&JointState {
                sequence: 1,
                ..JointState::default()
            })
            .unwrap();
        assert!(exec_b
            .receive_state(Duration::from_millis(5))
            .unwrap()
            .is_none());
    }
}
