//! The control loop glue: clock → transport poll → FSM tick → transport publish.
//!
//! One [`Controller::step`] per control period (the deploys publish at 500 Hz–1 kHz, note §3.5,
//! §7.4); nothing is published before the first valid state. It allocates nothing when the
//! transport does not.

use crate::clock::Clock;
use crate::fsm::{Fsm, Input, Mode};
use crate::hg::LowState;
use crate::transport::Transport;
use crate::DeployError;

/// An [`Fsm`] wired to a [`Transport`] and a [`Clock`].
pub struct Controller<T: Transport, C: Clock> {
    pub fsm: Fsm,
    pub transport: T,
    pub clock: C,
    state: LowState,
    poll_errors: u64,
    published: u64,
    withheld: u64,
}

impl<T: Transport, C: Clock> Controller<T, C> {
    pub fn new(fsm: Fsm, transport: T, clock: C) -> Self {
        Self {
            fsm,
            transport,
            clock,
            state: LowState::default(),
            poll_errors: 0,
            published: 0,
            withheld: 0,
        }
    }

    /// The last state received (all zero before the first).
    pub fn last_state(&self) -> &LowState {
        &self.state
    }

    /// Polls that failed so far.
    pub fn poll_errors(&self) -> u64 {
        self.poll_errors
    }

    /// Commands published so far.
    pub fn published(&self) -> u64 {
        self.published
    }

    /// Steps that published nothing because no valid state had arrived yet.
    pub fn withheld(&self) -> u64 {
        self.withheld
    }

    /// One step: read the clock, take the newest state, feed `input` (keyboard; the remote is
    /// read from the state) and `policy` (new targets, rad, `[29]`, or `None`), tick, publish.
    /// Returns the mode after the tick, or the publish error. A failed poll (e.g. a malformed
    /// sample) counts as "no new state" and is counted in [`Controller::poll_errors`]; if it
    /// persists, the FSM's stale-state rule damps.
    ///
    /// Nothing is published until the FSM has taken in a valid state ([`Fsm::has_valid_state`]):
    /// a command needs the robot's `mode_machine`, and a robot that has not been heard from is
    /// not commanded (counted in [`Controller::withheld`]).
    pub fn step(
        &mut self,
        input: Option<Input>,
        policy: Option<&[f32]>,
    ) -> Result<Mode, DeployError> {
        let now = self.clock.now();
        let fresh = match self.transport.poll_state(&mut self.state) {
            Ok(f) => f,
            Err(_) => {
                self.poll_errors += 1;
                false
            }
        };
        self.fsm
            .set_other_publishers(self.transport.other_publishers());
        if let Some(i) = input {
            self.fsm.input(i);
        }
        self.fsm.tick(now, fresh.then_some(&self.state), policy);
        if self.fsm.has_valid_state() {
            self.transport.publish(self.fsm.cmd())?;
            self.published += 1;
        } else {
            self.withheld += 1;
        }
        Ok(self.fsm.mode())
    }
}
