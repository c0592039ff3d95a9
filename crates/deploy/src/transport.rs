//! The transport between the controller and the robot: `rt/lowcmd` out, `rt/lowstate` in
//! (note §1.6, §7.1), plus the "is someone else already commanding the robot" check that
//! unitree_rl_lab `main.cpp` does before starting (note §1.7).
//!
//! [`Transport`] is the controller's side, [`RobotTransport`] the robot's (what a simulator bridge
//! needs). The DDS implementations of both are in `crate::dds` (feature `dds`: domain 0 on the
//! robot, 1 for the default unitree_mujoco; reader best-effort depth 1; type names
//! `unitree_hg::msg::dds_::LowCmd_` / `LowState_`). [`loopback`] is an in-memory pair for tests:
//! it carries real CDR samples through fixed buffers, so it exercises the wire encoding and
//! allocates nothing per message.

use std::sync::{Arc, Mutex, MutexGuard};

use crate::hg::{LowCmd, LowState};
use crate::DeployError;

/// Name of the command topic.
pub const TOPIC_LOWCMD: &str = "rt/lowcmd";
/// Name of the state topic.
pub const TOPIC_LOWSTATE: &str = "rt/lowstate";

/// What is known about the delivery of the commands published so far ([`Transport::delivery`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Delivery {
    /// Readers of `rt/lowcmd` known to the link, other than our own participant's.
    pub readers: usize,
    /// Of those, the ones that acknowledge what they receive (DDS RELIABLE). A BEST_EFFORT reader
    /// (the DDS default for readers, and what the Unitree SDKs create) never acknowledges.
    pub reliable: usize,
    /// Every acknowledging reader has acknowledged every command written so far.
    pub acknowledged: bool,
}

impl Delivery {
    /// Delivery is known: at least one reader, every reader acknowledges, and all have
    /// acknowledged everything. Where a reader cannot acknowledge, it is never known.
    pub fn confirmed(&self) -> bool {
        self.readers > 0 && self.reliable == self.readers && self.acknowledged
    }
}

impl std::fmt::Display for Delivery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.readers == 0 {
            return write!(f, "no reader of rt/lowcmd known");
        }
        let best_effort = self.readers - self.reliable;
        write!(f, "{} reader(s) of rt/lowcmd", self.readers)?;
        if self.reliable > 0 {
            let state = if self.acknowledged {
                "acknowledged everything"
            } else {
                "not all acknowledged"
            };
            write!(f, ", {} reliable: {state}", self.reliable)?;
        }
        if best_effort > 0 {
            write!(
                f,
                ", {best_effort} best-effort (they never acknowledge; covered by repetition)"
            )?;
        }
        Ok(())
    }
}

/// What the control loop needs from the robot link. Implementations should not allocate per
/// call on the steady-state path; the loopback does not, DDS cannot avoid it (see `crate::dds`).
pub trait Transport {
    /// Publishes one command (its CRC already set) on `rt/lowcmd`.
    fn publish(&mut self, cmd: &LowCmd) -> Result<(), DeployError>;
    /// Writes the newest `rt/lowstate` sample received since the previous call into `out` and
    /// returns `true`; returns `false` (leaving `out` untouched) when nothing new arrived.
    fn poll_state(&mut self, out: &mut LowState) -> Result<bool, DeployError>;
    /// Number of publishers on `rt/lowcmd` other than this transport's own writer.
    fn other_publishers(&self) -> usize;
    /// Delivery of the commands published so far, waiting up to `max_wait` for outstanding
    /// acknowledgements (zero: look, do not wait). May allocate (DDS reads its discovery
    /// database): for the stop sequence of [`crate::run_deploy`], not for every tick.
    fn delivery(&mut self, max_wait: std::time::Duration) -> Delivery;
}

/// What a robot (or a simulator standing in for one) needs from the link: `rt/lowstate` out,
/// `rt/lowcmd` in. Implementations must not allocate per call on the steady-state path where
/// they can avoid it (DDS cannot, see `crate::dds`).
pub trait RobotTransport {
    /// Publishes one state (its CRC already set) on `rt/lowstate`.
    fn publish_state(&mut self, state: &LowState) -> Result<(), DeployError>;
    /// Writes the newest `rt/lowcmd` sample received since the previous call into `out` and
    /// returns `true`; returns `false` (leaving `out` untouched) when nothing new arrived.
    fn poll_cmd(&mut self, out: &mut LowCmd) -> Result<bool, DeployError>;
}

struct Shared {
    cmd: [u8; LowCmd::CDR_SIZE],
    cmds_sent: u64,
    state: [u8; LowState::CDR_SIZE],
    state_new: bool,
    other_publishers: usize,
}

fn lock(s: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    s.lock().unwrap_or_else(|p| p.into_inner())
}

/// The controller end of a [`loopback`] pair.
pub struct LoopbackTransport {
    shared: Arc<Mutex<Shared>>,
}

/// The robot end of a [`loopback`] pair: what a simulated robot (or a test) uses.
#[derive(Clone)]
pub struct LoopbackRobot {
    shared: Arc<Mutex<Shared>>,
    /// Commands already returned by [`RobotTransport::poll_cmd`] on this handle.
    seen: u64,
}

/// An in-memory transport pair sharing one latest-sample slot per direction (like DDS KEEP_LAST 1).
pub fn loopback() -> (LoopbackTransport, LoopbackRobot) {
    let shared = Arc::new(Mutex::new(Shared {
        cmd: [0; LowCmd::CDR_SIZE],
        cmds_sent: 0,
        state: [0; LowState::CDR_SIZE],
        state_new: false,
        other_publishers: 0,
    }));
    (
        LoopbackTransport {
            shared: shared.clone(),
        },
        LoopbackRobot { shared, seen: 0 },
    )
}

impl Transport for LoopbackTransport {
    fn publish(&mut self, cmd: &LowCmd) -> Result<(), DeployError> {
        let mut s = lock(&self.shared);
        cmd.write_cdr(&mut s.cmd)?;
        s.cmds_sent += 1;
        Ok(())
    }
    fn poll_state(&mut self, out: &mut LowState) -> Result<bool, DeployError> {
        let mut s = lock(&self.shared);
        if !s.state_new {
            return Ok(false);
        }
        s.state_new = false;
        *out = LowState::from_cdr(&s.state)?;
        Ok(true)
    }
    fn other_publishers(&self) -> usize {
        lock(&self.shared).other_publishers
    }
    /// The loopback's one reader (the [`LoopbackRobot`] end) holds every command in its slot as
    /// soon as it is published: always delivered.
    fn delivery(&mut self, _max_wait: std::time::Duration) -> Delivery {
        Delivery {
            readers: 1,
            reliable: 1,
            acknowledged: true,
        }
    }
}

impl LoopbackRobot {
    /// Publishes a state sample (replacing an unread one). The CRC is sent as given.
    pub fn send_state(&self, state: &LowState) {
        let mut s = lock(&self.shared);
        state
            .write_cdr(&mut s.state)
            .expect("buffer sized from the type");
        s.state_new = true;
    }
    /// The last command received, decoded; `None` before the first.
    pub fn last_cmd(&self) -> Option<LowCmd> {
        let s = lock(&self.shared);
        (s.cmds_sent > 0).then(|| LowCmd::from_cdr(&s.cmd).expect("written by LowCmd::write_cdr"))
    }
    /// Commands received so far.
    pub fn cmds_received(&self) -> u64 {
        lock(&self.shared).cmds_sent
    }
    /// Simulates other processes publishing on `rt/lowcmd`.
    pub fn set_other_publishers(&self, n: usize) {
        lock(&self.shared).other_publishers = n;
    }
}

impl RobotTransport for LoopbackRobot {
    fn publish_state(&mut self, state: &LowState) -> Result<(), DeployError> {
        let mut s = lock(&self.shared);
        state.write_cdr(&mut s.state)?;
        s.state_new = true;
        Ok(())
    }
    fn poll_cmd(&mut self, out: &mut LowCmd) -> Result<bool, DeployError> {
        let s = lock(&self.shared);
        if s.cmds_sent == self.seen {
            return Ok(false);
        }
        self.seen = s.cmds_sent;
        *out = LowCmd::from_cdr(&s.cmd)?;
        Ok(true)
    }
}
