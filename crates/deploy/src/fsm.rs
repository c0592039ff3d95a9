//! The deploy state machine: what goes into every `LowCmd_` (note §3, §7.5).
//!
//! ```text
//!  ZeroTorque ──MoveToDefault──▶ MoveToDefault ──(after move_duration)──▶ Hold ──RunPolicy──▶ RunPolicy
//!      ▲                              ▲                                    │                    │
//!      │                              └──────────MoveToDefault─────────────┴────────────────────┘
//!      └──Reset── Damping ◀── Damp input (any mode) / safety rule (MoveToDefault, Hold, RunPolicy)
//! ```
//!
//! The sequence is the one of unitree_rl_gym `deploy_real.py` and `cpp_g1` (note §3.1, §3.2):
//! zero torque until Start, interpolate to the default pose over ~2 s, hold until A, run the
//! policy until Select, then damp forever. unitree_rl_lab's combos (note §3.3) are accepted too.
//!
//! **Remote bindings** ([`REMOTE_BINDINGS`]; a combo fires when all its buttons are held and one
//! of them went down this sample). Of all inputs fired in one tick (remote and keyboard), one that
//! applies in the current mode ([`Input::applies_in`]) wins over one that does not, then the
//! higher [`Input::priority`]: Select+Start damps in RunPolicy and resets in Damping.
//!
//! | input | remote | keyboard ([`Input::from_key`]) |
//! |---|---|---|
//! | [`Input::Damp`] | Select (rl_gym) or L2+B (rl_lab Passive) | space, `d` |
//! | [`Input::Reset`] (Damping → ZeroTorque) | Select+Start | `r` |
//! | [`Input::MoveToDefault`] | Start (rl_gym) or L2+Up (rl_lab FixStand) | `s` |
//! | [`Input::RunPolicy`] (from Hold only) | A (rl_gym) or R1+X (rl_lab Velocity) | `p` |
//!
//! **Commands per mode** (slots `0..29` = canonical joints; slots `29..35` always mode 1 with all
//! gains zero; every slot `mode = 1` as in the deploys; `dq = tau = 0` everywhere; `mode_pr` from
//! the config (0 = PR); `mode_machine` echoed from the last valid state; CRC set every tick):
//!
//! | mode | q (rad) | kp (N·m/rad) | kd (N·m·s/rad) |
//! |---|---|---|---|
//! | ZeroTorque | 0 | 0 | 0 |
//! | MoveToDefault | interpolation current → default, linear or cosine | `kp` (PD_GAINS) | `kd` (PD_GAINS) |
//! | Hold | default pose | `kp` | `kd` |
//! | RunPolicy | latest policy targets (29, canonical order, rad) | `kp` | `kd` |
//! | Damping | last measured q | 0 | `damping_kd` (default 8, rl_gym) |
//!
//! Every q target is clamped: MoveToDefault's and Hold's to `joint_limits` (default
//! [`crate::limits::joint_limits_rad`]), RunPolicy's to `policy_target_limits` (default
//! [`crate::limits::policy_target_limits_rad`]: the joint limits widened by `2·effort/kp`, so the
//! clamp bounds a wild output without changing the torque a trained policy's target applies).
//!
//! **Safety rules** (each one puts the FSM into Damping with a [`DampReason`], which stays until
//! [`Input::Reset`]):
//! * stale state: no *valid* `LowState` for longer than `state_timeout` while MoveToDefault,
//!   Hold or RunPolicy; a state whose CRC is wrong counts as missing (when `require_crc`);
//! * tip-over: projected gravity `g_b = R(q)ᵀ·(0,0,−1)` from the IMU quaternion has
//!   `g_b.z > −cos(tilt_limit)` (or the quaternion is not finite / zero);
//! * a policy output that is not 29 long or contains a non-finite value.
//!
//! ZeroTorque refuses to start (see [`Refusal`]) while another publisher is on `rt/lowcmd`
//! (unitree_rl_lab `main.cpp`, note §1.7), without a fresh valid state, or when tipped over; an
//! input that does not apply in the current mode is refused too. Each refusal is kept for the
//! caller to report ([`Fsm::take_refusal`]; `haic deploy` prints it with its reason).
//!
//! Until the first valid state the FSM has no `mode_machine` to echo; [`Fsm::has_valid_state`]
//! tells the controller, which publishes nothing before it (see [`crate::Controller::step`]).
//!
//! [`Fsm::tick`] allocates nothing; time is the caller's `now` (see [`crate::clock`]).

use std::time::Duration;

use haic_core::robot::{DEFAULT_JOINT_POS, NUM_JOINTS, PD_GAINS};

use crate::hg::{LowCmd, LowState, MotorCmd, MODE_PR_PR, MOTOR_MODE_ENABLE};
use crate::limits::{joint_limits_rad, policy_target_limits_rad};
use crate::remote::{ButtonEdges, Buttons, EdgeDetector, RemoteState};
use crate::DeployError;

/// The FSM's modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    ZeroTorque,
    MoveToDefault,
    Hold,
    RunPolicy,
    Damping,
}

impl Mode {
    /// Modes that command position (where the safety rules apply).
    pub fn is_active(self) -> bool {
        matches!(self, Mode::MoveToDefault | Mode::Hold | Mode::RunPolicy)
    }
}

/// Operator requests, from the remote or a keyboard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Input {
    /// Interpolate to the default pose (from ZeroTorque, Hold or RunPolicy).
    MoveToDefault,
    /// Start the policy (from Hold).
    RunPolicy,
    /// Damp now (from any mode).
    Damp,
    /// Leave Damping for ZeroTorque.
    Reset,
}

impl Input {
    /// Priority when two inputs arrive in one tick (higher wins): Damp > Reset > MoveToDefault > RunPolicy.
    pub fn priority(self) -> u8 {
        match self {
            Input::Damp => 3,
            Input::Reset => 2,
            Input::MoveToDefault => 1,
            Input::RunPolicy => 0,
        }
    }
    /// Keyboard mapping: `s` MoveToDefault, `p` RunPolicy, space or `d` Damp, `r` Reset.
    pub fn from_key(key: char) -> Option<Input> {
        match key.to_ascii_lowercase() {
            's' => Some(Input::MoveToDefault),
            'p' => Some(Input::RunPolicy),
            ' ' | 'd' => Some(Input::Damp),
            'r' => Some(Input::Reset),
            _ => None,
        }
    }
    /// Whether this input changes anything in `mode` (see the module's transition diagram).
    pub fn applies_in(self, mode: Mode) -> bool {
        match self {
            Input::Damp => mode != Mode::Damping,
            Input::Reset => mode == Mode::Damping,
            Input::MoveToDefault => matches!(mode, Mode::ZeroTorque | Mode::Hold | Mode::RunPolicy),
            Input::RunPolicy => mode == Mode::Hold,
        }
    }
    /// Of `a` and `b`, the one to act on in `mode`.
    pub fn pick(a: Option<Input>, b: Option<Input>, mode: Mode) -> Option<Input> {
        let key = |i: Input| (i.applies_in(mode), i.priority());
        match (a, b) {
            (Some(a), Some(b)) => Some(if key(b) > key(a) { b } else { a }),
            (a, b) => a.or(b),
        }
    }
    /// The input to act on in `mode` among the [`REMOTE_BINDINGS`] that fire on these edges.
    pub fn from_remote(edges: &ButtonEdges, mode: Mode) -> Option<Input> {
        REMOTE_BINDINGS
            .iter()
            .filter(|(combo, _)| edges.fired(*combo))
            .fold(None, |best, &(_, i)| Input::pick(best, Some(i), mode))
    }
}

/// Remote combos (see the module table).
pub const REMOTE_BINDINGS: [(Buttons, Input); 7] = [
    (Buttons::SELECT, Input::Damp),
    (Buttons::L2.with(Buttons::B), Input::Damp),
    (Buttons::SELECT.with(Buttons::START), Input::Reset),
    (Buttons::START, Input::MoveToDefault),
    (Buttons::L2.with(Buttons::UP), Input::MoveToDefault),
    (Buttons::A, Input::RunPolicy),
    (Buttons::R1.with(Buttons::X), Input::RunPolicy),
];

/// Why the FSM entered Damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DampReason {
    /// The operator asked ([`Input::Damp`]).
    Requested,
    /// No valid `LowState` within `state_timeout`.
    StaleState,
    /// Tilt beyond `tilt_limit` (or an invalid IMU quaternion).
    TipOver,
    /// The policy output contained NaN or ±∞.
    NonFiniteAction,
    /// The policy output was not [`NUM_JOINTS`] long.
    ActionLength { got: usize },
}

/// Why an input was not acted on ([`Fsm::take_refusal`]; its `Display` is the operator's message).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// Another process publishes on `rt/lowcmd`.
    OtherPublishers(usize),
    /// No valid `LowState` within `state_timeout`.
    NoFreshState,
    /// The robot is tilted beyond `tilt_limit`.
    TippedOver,
    /// The input does not apply in this mode.
    NotInMode { input: Input, mode: Mode },
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::OtherPublishers(n) => write!(
                f,
                "{n} other writer(s) on rt/lowcmd: another controller is commanding the robot; stop it first"
            ),
            Refusal::NoFreshState => write!(f, "no valid rt/lowstate within the state timeout (robot or bridge not publishing, or bad CRCs)"),
            Refusal::TippedOver => write!(f, "the pelvis IMU is tilted beyond the tilt limit (or its quaternion is invalid)"),
            Refusal::NotInMode { input, mode } => {
                let from = match input {
                    Input::MoveToDefault => "ZeroTorque, Hold or RunPolicy",
                    Input::RunPolicy => "Hold",
                    Input::Damp => "any mode but Damping",
                    Input::Reset => "Damping",
                };
                write!(f, "{input:?} does not apply in {mode:?} (it applies in {from})")
            }
        }
    }
}

/// Shape of the MoveToDefault trajectory over `s ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// `s` (deploy_real.py, cpp_g1, rl_lab FixStand).
    Linear,
    /// `(1 − cos πs)/2`: zero velocity at both ends.
    Cosine,
}

/// FSM settings. Arrays are `[29]`, canonical joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct FsmConfig {
    /// MoveToDefault duration (default 2 s, as deploy_real.py / cpp_g1).
    pub move_duration: Duration,
    pub interpolation: Interpolation,
    /// Longest gap between valid states before Damping (default 100 ms; the robot sends at ~500 Hz).
    pub state_timeout: Duration,
    /// Largest tilt of the pelvis from upright before Damping, rad (default 60°).
    pub tilt_limit_rad: f32,
    /// Damping-mode kd, N·m·s/rad (default 8, unitree_rl_gym; rl_lab uses 3).
    pub damping_kd: f32,
    /// Default pose, rad (default [`DEFAULT_JOINT_POS`]).
    pub default_pos: [f32; NUM_JOINTS],
    /// Position-mode stiffness, N·m/rad (default [`PD_GAINS`]).
    pub kp: [f32; NUM_JOINTS],
    /// Position-mode damping, N·m·s/rad (default [`PD_GAINS`]).
    pub kd: [f32; NUM_JOINTS],
    /// `(lo, hi)` target limits of MoveToDefault and Hold, rad (default [`joint_limits_rad`], from
    /// `haic_core::robot::model`).
    pub joint_limits: [(f32, f32); NUM_JOINTS],
    /// `(lo, hi)` limits of RunPolicy's targets, rad (default
    /// [`crate::limits::policy_target_limits_rad`] of `kp`: the joint limits widened by
    /// `2·effort/kp`, which leaves the PD torque of training unchanged; clamping a gripping
    /// policy's targets to the joint limits loosens its grip). Derived from the gains by
    /// [`FsmConfig::with_pose_and_gains`]: set `kp` through it rather than by hand.
    pub policy_target_limits: [(f32, f32); NUM_JOINTS],
    /// Drop states whose CRC is wrong (default true; the Python unitree_mujoco sets no CRC).
    pub require_crc: bool,
    /// `LowCmd_.mode_pr` (default 0 = PR).
    pub mode_pr: u8,
}

impl Default for FsmConfig {
    /// [`FsmConfig::with_pose_and_gains`] of [`DEFAULT_JOINT_POS`] and [`PD_GAINS`].
    fn default() -> Self {
        Self::with_pose_and_gains(
            &DEFAULT_JOINT_POS,
            &PD_GAINS.map(|g| g.kp),
            &PD_GAINS.map(|g| g.kd),
        )
    }
}

impl FsmConfig {
    /// The defaults with this default pose (rad), stiffness (N·m/rad) and damping (N·m·s/rad),
    /// canonical joint order `[29]`; RunPolicy's target clamp (`policy_target_limits`) is derived
    /// from `kp` here, in f64, so a configuration built this way cannot clamp by other gains than
    /// the ones it commands.
    pub fn with_pose_and_gains(
        default_pos_rad: &[f64; NUM_JOINTS],
        kp: &[f64; NUM_JOINTS],
        kd: &[f64; NUM_JOINTS],
    ) -> Self {
        Self {
            move_duration: Duration::from_secs(2),
            interpolation: Interpolation::Linear,
            state_timeout: Duration::from_millis(100),
            tilt_limit_rad: 60f32.to_radians(),
            damping_kd: 8.0,
            default_pos: default_pos_rad.map(|q| q as f32),
            kp: kp.map(|g| g as f32),
            kd: kd.map(|g| g as f32),
            joint_limits: joint_limits_rad().map(|(lo, hi)| (lo as f32, hi as f32)),
            policy_target_limits: policy_target_limits_rad(kp)
                .map(|(lo, hi)| (lo as f32, hi as f32)),
            require_crc: true,
            mode_pr: MODE_PR_PR,
        }
    }

    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), DeployError> {
        let bad = |field, reason: String| Err(DeployError::Config { field, reason });
        if self.move_duration.is_zero() {
            return bad("move_duration", "must be > 0".into());
        }
        if self.state_timeout.is_zero() {
            return bad("state_timeout", "must be > 0".into());
        }
        if !(self.tilt_limit_rad > 0.0 && self.tilt_limit_rad <= std::f32::consts::PI) {
            return bad(
                "tilt_limit_rad",
                format!("must be in (0, π], got {}", self.tilt_limit_rad),
            );
        }
        if !(self.damping_kd.is_finite() && self.damping_kd >= 0.0) {
            return bad(
                "damping_kd",
                format!("must be finite and ≥ 0, got {}", self.damping_kd),
            );
        }
        for j in 0..NUM_JOINTS {
            let (lo, hi) = self.joint_limits[j];
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(
                    "joint_limits",
                    format!("joint {j}: need finite lo < hi, got ({lo}, {hi})"),
                );
            }
            let (plo, phi) = self.policy_target_limits[j];
            if !(plo.is_finite() && phi.is_finite() && plo <= lo && hi <= phi) {
                return bad(
                    "policy_target_limits",
                    format!("joint {j}: need finite limits around joint_limits ({lo}, {hi}), got ({plo}, {phi})"),
                );
            }
            if !(lo..=hi).contains(&self.default_pos[j]) {
                return bad(
                    "default_pos",
                    format!("joint {j}: {} outside [{lo}, {hi}]", self.default_pos[j]),
                );
            }
            for (field, v) in [("kp", self.kp[j]), ("kd", self.kd[j])] {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(field, format!("joint {j}: must be finite and ≥ 0, got {v}"));
                }
            }
        }
        Ok(())
    }
}

/// Counters for logging.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FsmStats {
    pub ticks: u64,
    /// States accepted (CRC valid or not required).
    pub states_ok: u64,
    /// States dropped for a wrong CRC.
    pub states_bad_crc: u64,
    /// Inputs refused (see [`Refusal`]).
    pub refusals: u64,
}

/// Projected gravity `R(q)ᵀ·(0, 0, −1)` in the body frame for a quaternion `[w, x, y, z]`
/// (normalised here). `[0, 0, −1]` when upright; `None` for a zero or non-finite quaternion.
pub fn projected_gravity(q: [f32; 4]) -> Option<[f32; 3]> {
    let [w, x, y, z] = q;
    let n2 = w * w + x * x + y * y + z * z;
    if !(n2.is_finite() && n2 > 1e-12) {
        return None;
    }
    Some([
        -2.0 * (x * z - w * y) / n2,
        -2.0 * (y * z + w * x) / n2,
        -(w * w - x * x - y * y + z * z) / n2,
    ])
}

/// The deploy FSM. Owns one preallocated [`LowCmd`] that [`Fsm::tick`] rewrites.
pub struct Fsm {
    cfg: FsmConfig,
    cos_tilt: f32,
    mode: Mode,
    cmd: LowCmd,
    /// Current position target (Hold / RunPolicy / end of MoveToDefault), rad.
    target: [f32; NUM_JOINTS],
    move_from: [f32; NUM_JOINTS],
    move_t0: Duration,
    measured_q: [f32; NUM_JOINTS],
    quat: [f32; 4],
    mode_machine: u8,
    last_valid: Option<Duration>,
    edges: EdgeDetector,
    pending: Option<Input>,
    other_publishers: usize,
    damp_reason: Option<DampReason>,
    refusal: Option<Refusal>,
    new_refusal: Option<(Input, Refusal)>,
    stats: FsmStats,
}

impl Fsm {
    /// A new FSM in ZeroTorque. Fails if the config is out of range.
    pub fn new(cfg: FsmConfig) -> Result<Self, DeployError> {
        cfg.validate()?;
        Ok(Self {
            cos_tilt: cfg.tilt_limit_rad.cos(),
            target: cfg.default_pos,
            cfg,
            mode: Mode::ZeroTorque,
            cmd: LowCmd::default(),
            move_from: [0.0; NUM_JOINTS],
            move_t0: Duration::ZERO,
            measured_q: [0.0; NUM_JOINTS],
            quat: [1.0, 0.0, 0.0, 0.0],
            mode_machine: 0,
            last_valid: None,
            edges: EdgeDetector::default(),
            pending: None,
            other_publishers: 0,
            damp_reason: None,
            refusal: None,
            new_refusal: None,
            stats: FsmStats::default(),
        })
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn config(&self) -> &FsmConfig {
        &self.cfg
    }
    /// Why the FSM is damping (`None` outside Damping).
    pub fn damp_reason(&self) -> Option<DampReason> {
        self.damp_reason
    }
    /// The most recent input that was refused (cleared by the next accepted transition).
    pub fn last_refusal(&self) -> Option<Refusal> {
        self.refusal
    }
    /// The input refused since the previous call, with the reason; `None` if none was (of
    /// several refused in between, the latest). For telling the operator once per refusal.
    pub fn take_refusal(&mut self) -> Option<(Input, Refusal)> {
        self.new_refusal.take()
    }
    /// Whether a valid `LowState` has been taken in since the FSM was made: until then there is
    /// no `mode_machine` to echo, and [`crate::Controller`] publishes nothing.
    pub fn has_valid_state(&self) -> bool {
        self.last_valid.is_some()
    }
    /// `mode_machine` of the last valid state (0 before the first).
    pub fn mode_machine(&self) -> u8 {
        self.mode_machine
    }
    pub fn stats(&self) -> FsmStats {
        self.stats
    }
    /// The command written by the last tick.
    pub fn cmd(&self) -> &LowCmd {
        &self.cmd
    }
    /// Queues an operator input (keyboard) for the next tick; of several, the one
    /// [`Input::pick`] prefers in the current mode is kept.
    pub fn input(&mut self, input: Input) {
        self.pending = Input::pick(self.pending, Some(input), self.mode);
    }
    /// Publishers on `rt/lowcmd` other than ours, as last seen by the transport.
    pub fn set_other_publishers(&mut self, n: usize) {
        self.other_publishers = n;
    }
    /// Forces Damping (e.g. on a transport error).
    pub fn damp(&mut self, reason: DampReason) {
        if self.mode != Mode::Damping {
            self.mode = Mode::Damping;
            self.damp_reason = Some(reason);
        }
    }

    /// One control step at time `now`.
    ///
    /// * `state`: the `LowState` received since the previous tick, `None` if nothing new.
    /// * `policy`: new policy joint targets, rad, `[29]` canonical order, `None` if no new
    ///   output this tick (the previous targets are held). Used only in RunPolicy.
    ///
    /// Returns the command to publish (CRC set). Allocates nothing.
    pub fn tick(
        &mut self,
        now: Duration,
        state: Option<&LowState>,
        policy: Option<&[f32]>,
    ) -> &LowCmd {
        self.stats.ticks += 1;
        let remote = match state {
            Some(s) => self
                .ingest(now, s)
                .and_then(|e| Input::from_remote(&e, self.mode)),
            None => None,
        };
        let fresh = self
            .last_valid
            .is_some_and(|t| now.saturating_sub(t) <= self.cfg.state_timeout);
        if let Some(i) = Input::pick(self.pending.take(), remote, self.mode) {
            self.apply(i, now, fresh);
        }
        if self.mode.is_active() {
            if !fresh {
                self.damp(DampReason::StaleState);
            } else if self.tipped() {
                self.damp(DampReason::TipOver);
            }
        }
        if let (Mode::RunPolicy, Some(p)) = (self.mode, policy) {
            if p.len() != NUM_JOINTS {
                self.damp(DampReason::ActionLength { got: p.len() });
            } else if p.iter().any(|v| !v.is_finite()) {
                self.damp(DampReason::NonFiniteAction);
            } else {
                self.target.copy_from_slice(p);
            }
        }
        if self.mode == Mode::MoveToDefault {
            let s = (now.saturating_sub(self.move_t0).as_secs_f32()
                / self.cfg.move_duration.as_secs_f32())
            .min(1.0);
            let s = match self.cfg.interpolation {
                Interpolation::Linear => s,
                Interpolation::Cosine => 0.5 * (1.0 - (std::f32::consts::PI * s).cos()),
            };
            for j in 0..NUM_JOINTS {
                self.target[j] =
                    self.move_from[j] + (self.cfg.default_pos[j] - self.move_from[j]) * s;
            }
            if now.saturating_sub(self.move_t0) >= self.cfg.move_duration {
                self.target = self.cfg.default_pos;
                self.mode = Mode::Hold;
            }
        }
        self.write_cmd();
        &self.cmd
    }

    /// Takes in a received state; returns its remote button edges, if valid.
    fn ingest(&mut self, now: Duration, s: &LowState) -> Option<ButtonEdges> {
        if self.cfg.require_crc && !s.crc_valid() {
            self.stats.states_bad_crc += 1;
            return None;
        }
        self.stats.states_ok += 1;
        self.last_valid = Some(now);
        for (q, m) in self.measured_q.iter_mut().zip(&s.motor_state) {
            *q = m.q;
        }
        self.quat = s.imu_state.quaternion;
        self.mode_machine = s.mode_machine;
        Some(
            self.edges
                .update(RemoteState::decode(&s.wireless_remote).buttons),
        )
    }

    fn tipped(&self) -> bool {
        projected_gravity(self.quat).is_none_or(|g| g[2] > -self.cos_tilt)
    }

    fn apply(&mut self, input: Input, now: Duration, fresh: bool) {
        let refuse = match (input, self.mode) {
            (Input::Damp, Mode::Damping) => None,
            (Input::Damp, _) => {
                self.damp(DampReason::Requested);
                None
            }
            (Input::Reset, Mode::Damping) => {
                self.mode = Mode::ZeroTorque;
                self.damp_reason = None;
                None
            }
            (Input::MoveToDefault, Mode::ZeroTorque | Mode::Hold | Mode::RunPolicy) => {
                if self.mode == Mode::ZeroTorque && self.other_publishers > 0 {
                    Some(Refusal::OtherPublishers(self.other_publishers))
                } else if !fresh {
                    Some(Refusal::NoFreshState)
                } else if self.mode == Mode::ZeroTorque && self.tipped() {
                    Some(Refusal::TippedOver)
                } else {
                    self.move_from = self.measured_q;
                    self.move_t0 = now;
                    self.mode = Mode::MoveToDefault;
                    None
                }
            }
            (Input::RunPolicy, Mode::Hold) => {
                self.mode = Mode::RunPolicy;
                None
            }
            (input, mode) => Some(Refusal::NotInMode { input, mode }),
        };
        if let Some(r) = refuse {
            self.new_refusal = Some((input, r));
            self.stats.refusals += 1;
        }
        self.refusal = refuse;
    }

    fn write_cmd(&mut self) {
        let cfg = &self.cfg;
        self.cmd.mode_pr = cfg.mode_pr;
        self.cmd.mode_machine = self.mode_machine;
        for (i, m) in self.cmd.motor_cmd.iter_mut().enumerate() {
            *m = MotorCmd {
                mode: MOTOR_MODE_ENABLE,
                ..MotorCmd::ZERO
            };
            if i >= NUM_JOINTS {
                continue;
            }
            match self.mode {
                Mode::ZeroTorque => {}
                Mode::MoveToDefault | Mode::Hold | Mode::RunPolicy => {
                    let (lo, hi) = if self.mode == Mode::RunPolicy {
                        cfg.policy_target_limits[i]
                    } else {
                        cfg.joint_limits[i]
                    };
                    m.q = self.target[i].clamp(lo, hi);
                    m.kp = cfg.kp[i];
                    m.kd = cfg.kd[i];
                }
                Mode::Damping => {
                    m.q = self.measured_q[i];
                    m.kd = cfg.damping_kd;
                }
            }
        }
        self.cmd.reserve = [0; 4];
        self.cmd.set_crc();
    }
}
