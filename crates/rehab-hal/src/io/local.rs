//! In-process link: two bounded channels (preallocated, no allocation per
//! message), for a plant running in the executive's process or thread.

use std::sync::mpsc::{
    sync_channel, Receiver, RecvTimeoutError, SyncSender, TryRecvError, TrySendError,
};
use std::time::Duration;

use super::{ExecutiveIo, PlantIo, ReceiveError, SendError};
use crate::msg::{JointCommand, JointState};

/// Messages buffered per direction; a full channel drops the newest
/// message, as a full iceoryx2 buffer would overwrite the oldest: either
/// way the receiver sees a gap in the sequence and the deadline logic acts.
pub const LOCAL_CAPACITY: usize = 8;

/// Executive end of an in-process link.
pub struct LocalExecutive {
    states: Receiver<JointState>,
    commands: SyncSender<JointCommand>,
}

/// Plant end of an in-process link.
pub struct LocalPlant {
    states: SyncSender<JointState>,
    commands: Receiver<JointCommand>,
}

/// A connected pair of ends.
pub fn local_link() -> (LocalExecutive, LocalPlant) {
    let (state_tx, state_rx) = sync_channel(LOCAL_CAPACITY);
    let (command_tx, command_rx) = sync_channel(LOCAL_CAPACITY);
    (
        LocalExecutive {
            states: state_rx,
            commands: command_tx,
        },
        LocalPlant {
            states: state_tx,
            commands: command_rx,
        },
    )
}

fn receive<T>(rx: &Receiver<T>, timeout: Duration) -> Result<Option<T>, ReceiveError> {
    if timeout.is_zero() {
        return match rx.try_recv() {
            Ok(v) => Ok(Some(v)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => Err(ReceiveError::Disconnected),
        };
    }
    match rx.recv_timeout(timeout) {
        Ok(v) => Ok(Some(v)),
        Err(RecvTimeoutError::Timeout) => Ok(None),
        Err(RecvTimeoutError::Disconnected) => Err(ReceiveError::Disconnected),
    }
}

fn send<T>(tx: &SyncSender<T>, value: T) -> Result<(), SendError> {
    match tx.try_send(value) {
        Ok(()) | Err(TrySendError::Full(_)) => Ok(()),
        Err(TrySendError::Disconnected(_)) => Err(SendError::Disconnected),
    }
}

impl ExecutiveIo for LocalExecutive {
    fn receive_state(&mut self, timeout: Duration) -> Result<Option<JointState>, ReceiveError> {
        receive(&self.states, timeout)
    }
    fn send_command(&mut self, command: &JointCommand) -> Result<(), SendError> {
        send(&self.commands, *command)
    }
}

impl PlantIo for LocalPlant {
    fn publish_state(&mut self, state: &JointState) -> Result<(), SendError> {
        send(&self.states, *state)
    }
    fn receive_command(&mut self, timeout: Duration) -> Result<Option<JointCommand>, ReceiveError> {
        receive(&self.commands, timeout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::Mode;

    #[test]
    fn messages_cross_in_order_and_a_dropped_peer_is_reported() {
        let (mut exec, mut plant) = local_link();
        for k in 1..=3 {
            let s = JointState {
                sequence: k,
                ..JointState::default()
            };
            plant.publish_state(&s).unwrap();
        }
        for k in 1..=3 {
            let s = exec.receive_state(Duration::ZERO).unwrap().unwrap();
            assert_eq!(s.sequence, k);
        }
        assert!(exec
            .receive_state(Duration::from_millis(1))
            .unwrap()
            .is_none());
        exec.send_command(&JointCommand::passive(3, Mode::Hold))
            .unwrap();
        assert_eq!(
            plant
                .receive_command(Duration::ZERO)
                .unwrap()
                .unwrap()
                .state_sequence,
            3
        );
        drop(exec);
        assert!(matches!(
            plant.receive_command(Duration::ZERO),
            Err(ReceiveError::Disconnected)
        ));
    }
}
