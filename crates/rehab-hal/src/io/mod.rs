//! Joint IO between the executive and the plant: the [`ExecutiveIo`] and
//! [`PlantIo`] traits, with two implementations, so the same executive and
//! plant-server code runs against either:
//!
//! - [`ipc`]: iceoryx2 shared memory between two processes (publish-
//!   subscribe for the messages, events to wake the receiver), one
//!   namespace per robot;
//! - [`local`]: bounded in-process channels, for a plant in the
//!   executive's process (the simulators' `--plant` option) and for tests.
//!
//! The transports move raw messages; validation is the receiver's job
//! ([`crate::msg::validate_state`], [`crate::msg::validate_command`]), so
//! that every refusal is counted in one place.

pub mod ipc;
pub mod local;

use core::fmt;
use std::time::Duration;

use crate::msg::{JointCommand, JointState};

/// Why a link could not be opened.
#[derive(Debug)]
pub enum ConnectError {
    /// The namespace or a service name derived from it is not valid.
    InvalidName(String),
    /// The iceoryx2 node could not be created.
    Node(String),
    /// A service could not be opened or created (for example a peer
    /// created it with another message layout).
    Service(String),
    /// A port (publisher, subscriber, notifier, listener) could not be
    /// created, for example because the service's port limit is reached.
    Port(String),
}

impl fmt::Display for ConnectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConnectError::InvalidName(s) => write!(f, "invalid service name: {s}"),
            ConnectError::Node(s) => write!(f, "cannot create the iceoryx2 node: {s}"),
            ConnectError::Service(s) => write!(f, "cannot open the service: {s}"),
            ConnectError::Port(s) => write!(f, "cannot create a port: {s}"),
        }
    }
}

impl std::error::Error for ConnectError {}

/// Why a message could not be sent.
#[derive(Debug)]
pub enum SendError {
    /// No sample could be loaned from shared memory (all in use).
    Loan(String),
    /// The transport refused the sample.
    Transport(String),
    /// The peer of an in-process link is gone.
    Disconnected,
}

impl fmt::Display for SendError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SendError::Loan(s) => write!(f, "cannot loan a sample: {s}"),
            SendError::Transport(s) => write!(f, "cannot send: {s}"),
            SendError::Disconnected => write!(f, "the peer is gone"),
        }
    }
}

impl std::error::Error for SendError {}

/// Why receiving failed (a timeout is not an error: it returns `None`).
#[derive(Debug)]
pub enum ReceiveError {
    /// The transport failed while receiving or waiting.
    Transport(String),
    /// The peer of an in-process link is gone.
    Disconnected,
}

impl fmt::Display for ReceiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReceiveError::Transport(s) => write!(f, "cannot receive: {s}"),
            ReceiveError::Disconnected => write!(f, "the peer is gone"),
        }
    }
}

impl std::error::Error for ReceiveError {}

/// The executive's side of the link.
pub trait ExecutiveIo {
    /// The oldest unread state, waiting up to `timeout` for one; `None`
    /// when none arrived in time.
    fn receive_state(&mut self, timeout: Duration) -> Result<Option<JointState>, ReceiveError>;
    /// Publishes a command and wakes the plant.
    fn send_command(&mut self, command: &JointCommand) -> Result<(), SendError>;
    /// Whether a plant still serves the link, after removing the resources
    /// of dead processes: asked when a state is late, to tell a dead plant
    /// (act now) from a late one (wait a little longer). The default, for
    /// links that report a vanished peer as [`ReceiveError::Disconnected`],
    /// is `true`.
    fn plant_present(&mut self) -> bool {
        true
    }
}

/// The plant's side of the link.
pub trait PlantIo {
    /// Publishes a state and wakes the executive.
    fn publish_state(&mut self, state: &JointState) -> Result<(), SendError>;
    /// The oldest unread command, waiting up to `timeout` for one; `None`
    /// when none arrived in time.
    fn receive_command(&mut self, timeout: Duration) -> Result<Option<JointCommand>, ReceiveError>;
}
