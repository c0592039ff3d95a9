//! The `unitree_hg` low-level messages of the G1, field for field as the IDL in
//! unitree_sdk2 `include/unitree/idl/hg/*.hpp` and unitree_sdk2_python
//! `unitree_sdk2py/idl/unitree_hg/msg/dds_/*.py` (note §2).
//!
//! | Rust | IDL type (wire name) | topic |
//! |---|---|---|
//! | [`LowCmd`] | `unitree_hg::msg::dds_::LowCmd_` | `rt/lowcmd` (user → robot) |
//! | [`LowState`] | `unitree_hg::msg::dds_::LowState_` | `rt/lowstate` (robot → user) |
//! | [`ImuState`] | `unitree_hg::msg::dds_::IMUState_` | inside `LowState_`; alone on `rt/secondary_imu` |
//! | [`MotorCmd`], [`MotorState`] | `MotorCmd_`, `MotorState_` | inside the above |
//!
//! All types are `@final`, key-less, classic CDR (XCDR1) little-endian (note §1.5). Sizes
//! (note §2.2): `LowCmd_` CDR payload 1000 B, C `sizeof` 1004 B; `LowState_` 2088 B / 2092 B.
//! Motor slots: 35 (`NUM_MOTORS`); slots `0..29` are the G1 joints in the canonical order
//! [`haic_core::robot::JOINT_NAMES`] (= SDK motor index, note §4), slots `29..35` are unused by
//! the 29-DoF body.
//!
//! CRC (note §2.2): [`LowCmd::set_crc`] must be called on every command before it is published;
//! [`LowState::crc_valid`] checks a received state. `mode_machine` is echoed from the state
//! into the command (note §2.1, deploy_real.py / cpp_g1); `mode_pr` 0 = PR (series pitch/roll,
//! what every deploy uses), 1 = AB (raw parallel-linkage motors).

use crate::cdr::{self, Dec, Enc, Encode};
use crate::crc::sdk_crc;
use crate::DeployError;

/// Motor slots in every `unitree_hg` message.
pub const NUM_MOTORS: usize = 35;
/// Bytes of `LowState_.wireless_remote`.
pub const WIRELESS_REMOTE_LEN: usize = 40;

/// `mode_pr` value: series pitch/roll joint-space control of ankles and waist (the default).
pub const MODE_PR_PR: u8 = 0;
/// `mode_pr` value: raw A/B motors of the parallel linkages (indices 4/5, 10/11, 13/14).
pub const MODE_PR_AB: u8 = 1;
/// `MotorCmd_.mode` value: motor enabled (the deploys set it on all 35 slots).
pub const MOTOR_MODE_ENABLE: u8 = 1;

/// `MotorCmd_`: one motor's command. The motor applies
/// `tau_cmd = tau + kp·(q − q_meas) + kd·(dq − dq_meas)` (note §2.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorCmd {
    /// 1 = enable, 0 = disable.
    pub mode: u8,
    /// Position target, rad.
    pub q: f32,
    /// Velocity target, rad/s.
    pub dq: f32,
    /// Feed-forward torque, N·m.
    pub tau: f32,
    /// Stiffness, N·m/rad.
    pub kp: f32,
    /// Damping, N·m·s/rad.
    pub kd: f32,
    pub reserve: u32,
}

/// `LowCmd_`: the whole-body command on `rt/lowcmd`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowCmd {
    /// [`MODE_PR_PR`] or [`MODE_PR_AB`].
    pub mode_pr: u8,
    /// Robot type echoed from [`LowState::mode_machine`] (5 on a 29-DoF G1, 0 in some sims).
    pub mode_machine: u8,
    /// `[35]`; `0..29` in the canonical joint order.
    pub motor_cmd: [MotorCmd; NUM_MOTORS],
    pub reserve: [u32; 4],
    /// SDK CRC32 of the C layout; see [`LowCmd::set_crc`].
    pub crc: u32,
}

/// `IMUState_`: an IMU sample (on G1 `LowState_.imu_state` is the pelvis IMU).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuState {
    /// Orientation, `[w, x, y, z]`, body → world.
    pub quaternion: [f32; 4],
    /// Angular velocity in the body frame, rad/s.
    pub gyroscope: [f32; 3],
    /// Specific force in the body frame, m/s².
    pub accelerometer: [f32; 3],
    /// Roll, pitch, yaw, rad.
    pub rpy: [f32; 3],
    /// °C.
    pub temperature: i16,
}

/// `MotorState_`: one motor's measurement.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorState {
    pub mode: u8,
    /// Position, rad.
    pub q: f32,
    /// Velocity, rad/s.
    pub dq: f32,
    /// Acceleration, rad/s².
    pub ddq: f32,
    /// Estimated torque, N·m.
    pub tau_est: f32,
    /// °C (two sensors).
    pub temperature: [i16; 2],
    /// Supply voltage, V.
    pub vol: f32,
    pub sensor: [u32; 2],
    /// Error code; non-zero is a motor fault.
    pub motorstate: u32,
    pub reserve: [u32; 4],
}

/// `LowState_`: the whole-body state on `rt/lowstate`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowState {
    pub version: [u32; 2],
    pub mode_pr: u8,
    /// Robot type (4 = 23-DoF, 5 = 29-DoF in unitree_mujoco; 0 = "simulation" in dds_wrapper).
    pub mode_machine: u8,
    /// Increments every 1 ms on the robot (the sim sets `round(sim_time / 1 ms)`).
    pub tick: u32,
    pub imu_state: ImuState,
    /// `[35]`; `0..29` in the canonical joint order.
    pub motor_state: [MotorState; NUM_MOTORS],
    /// Remote-controller bytes; see [`crate::remote`].
    pub wireless_remote: [u8; WIRELESS_REMOTE_LEN],
    pub reserve: [u32; 4],
    /// SDK CRC32 of the C layout; see [`LowState::crc_valid`].
    pub crc: u32,
}

impl MotorCmd {
    pub const ZERO: Self = Self {
        mode: 0,
        q: 0.0,
        dq: 0.0,
        tau: 0.0,
        kp: 0.0,
        kd: 0.0,
        reserve: 0,
    };
}
impl MotorState {
    pub const ZERO: Self = Self {
        mode: 0,
        q: 0.0,
        dq: 0.0,
        ddq: 0.0,
        tau_est: 0.0,
        temperature: [0; 2],
        vol: 0.0,
        sensor: [0; 2],
        motorstate: 0,
        reserve: [0; 4],
    };
}
impl ImuState {
    pub const ZERO: Self = Self {
        quaternion: [0.0; 4],
        gyroscope: [0.0; 3],
        accelerometer: [0.0; 3],
        rpy: [0.0; 3],
        temperature: 0,
    };
}

impl Default for LowCmd {
    /// All zero (mode 0 on every motor, CRC 0 — not a valid CRC).
    fn default() -> Self {
        Self {
            mode_pr: 0,
            mode_machine: 0,
            motor_cmd: [MotorCmd::ZERO; NUM_MOTORS],
            reserve: [0; 4],
            crc: 0,
        }
    }
}
impl Default for LowState {
    /// All zero (CRC 0 — not a valid CRC).
    fn default() -> Self {
        Self {
            version: [0; 2],
            mode_pr: 0,
            mode_machine: 0,
            tick: 0,
            imu_state: ImuState::ZERO,
            motor_state: [MotorState::ZERO; NUM_MOTORS],
            wireless_remote: [0; WIRELESS_REMOTE_LEN],
            reserve: [0; 4],
            crc: 0,
        }
    }
}

impl Encode for MotorCmd {
    const TYPE_NAME: &'static str = "unitree_hg::msg::dds_::MotorCmd_";
    const CDR_PAYLOAD_SIZE: usize = 28;
    const C_SIZE: usize = 28;
    fn encode(&self, e: &mut Enc<'_>) {
        e.begin_struct();
        e.u8(self.mode);
        for v in [self.q, self.dq, self.tau, self.kp, self.kd] {
            e.f32(v);
        }
        e.u32(self.reserve);
        e.end_struct();
    }
    fn decode(d: &mut Dec<'_>) -> Self {
        Self {
            mode: d.u8(),
            q: d.f32(),
            dq: d.f32(),
            tau: d.f32(),
            kp: d.f32(),
            kd: d.f32(),
            reserve: d.u32(),
        }
    }
}

impl Encode for LowCmd {
    const TYPE_NAME: &'static str = "unitree_hg::msg::dds_::LowCmd_";
    const CDR_PAYLOAD_SIZE: usize = 1000;
    const C_SIZE: usize = 1004;
    fn encode(&self, e: &mut Enc<'_>) {
        e.begin_struct();
        e.u8(self.mode_pr);
        e.u8(self.mode_machine);
        for m in &self.motor_cmd {
            m.encode(e);
        }
        for &r in &self.reserve {
            e.u32(r);
        }
        e.u32(self.crc);
        e.end_struct();
    }
    fn decode(d: &mut Dec<'_>) -> Self {
        // Struct-literal fields and `from_fn` elements are evaluated in order.
        Self {
            mode_pr: d.u8(),
            mode_machine: d.u8(),
            motor_cmd: std::array::from_fn(|_| MotorCmd::decode(d)),
            reserve: std::array::from_fn(|_| d.u32()),
            crc: d.u32(),
        }
    }
}

impl Encode for ImuState {
    const TYPE_NAME: &'static str = "unitree_hg::msg::dds_::IMUState_";
    const CDR_PAYLOAD_SIZE: usize = 54;
    const C_SIZE: usize = 56;
    fn encode(&self, e: &mut Enc<'_>) {
        e.begin_struct();
        let floats = self
            .quaternion
            .iter()
            .chain(&self.gyroscope)
            .chain(&self.accelerometer)
            .chain(&self.rpy);
        for &v in floats {
            e.f32(v);
        }
        e.i16(self.temperature);
        e.end_struct();
    }
    fn decode(d: &mut Dec<'_>) -> Self {
        let mut s = Self::ZERO;
        for v in s
            .quaternion
            .iter_mut()
            .chain(&mut s.gyroscope)
            .chain(&mut s.accelerometer)
            .chain(&mut s.rpy)
        {
            *v = d.f32();
        }
        s.temperature = d.i16();
        s
    }
}

impl Encode for MotorState {
    const TYPE_NAME: &'static str = "unitree_hg::msg::dds_::MotorState_";
    const CDR_PAYLOAD_SIZE: usize = 56;
    const C_SIZE: usize = 56;
    fn encode(&self, e: &mut Enc<'_>) {
        e.begin_struct();
        e.u8(self.mode);
        for v in [self.q, self.dq, self.ddq, self.tau_est] {
            e.f32(v);
        }
        e.i16(self.temperature[0]);
        e.i16(self.temperature[1]);
        e.f32(self.vol);
        for &v in self
            .sensor
            .iter()
            .chain([self.motorstate].iter())
            .chain(&self.reserve)
        {
            e.u32(v);
        }
        e.end_struct();
    }
    fn decode(d: &mut Dec<'_>) -> Self {
        let mut s = Self::ZERO;
        s.mode = d.u8();
        s.q = d.f32();
        s.dq = d.f32();
        s.ddq = d.f32();
        s.tau_est = d.f32();
        s.temperature = [d.i16(), d.i16()];
        s.vol = d.f32();
        s.sensor = [d.u32(), d.u32()];
        s.motorstate = d.u32();
        for r in &mut s.reserve {
            *r = d.u32();
        }
        s
    }
}

impl Encode for LowState {
    const TYPE_NAME: &'static str = "unitree_hg::msg::dds_::LowState_";
    const CDR_PAYLOAD_SIZE: usize = 2088;
    const C_SIZE: usize = 2092;
    fn encode(&self, e: &mut Enc<'_>) {
        e.begin_struct();
        e.u32(self.version[0]);
        e.u32(self.version[1]);
        e.u8(self.mode_pr);
        e.u8(self.mode_machine);
        e.u32(self.tick);
        self.imu_state.encode(e);
        for m in &self.motor_state {
            m.encode(e);
        }
        for &b in &self.wireless_remote {
            e.u8(b);
        }
        for &r in &self.reserve {
            e.u32(r);
        }
        e.u32(self.crc);
        e.end_struct();
    }
    fn decode(d: &mut Dec<'_>) -> Self {
        Self {
            version: [d.u32(), d.u32()],
            mode_pr: d.u8(),
            mode_machine: d.u8(),
            tick: d.u32(),
            imu_state: ImuState::decode(d),
            motor_state: std::array::from_fn(|_| MotorState::decode(d)),
            wireless_remote: std::array::from_fn(|_| d.u8()),
            reserve: std::array::from_fn(|_| d.u32()),
            crc: d.u32(),
        }
    }
}

macro_rules! cdr_methods {
    ($t:ty) => {
        impl $t {
            /// Serialized CDR sample size, bytes: 4-byte header + payload.
            pub const CDR_SIZE: usize = 4 + <$t as Encode>::CDR_PAYLOAD_SIZE;
            /// Writes the CDR_LE sample (header + payload) into `out`; returns the bytes written.
            pub fn write_cdr(&self, out: &mut [u8]) -> Result<usize, DeployError> {
                cdr::write_cdr(self, out)
            }
            /// The CDR_LE sample as a new `Vec` (not for the real-time path).
            pub fn to_cdr(&self) -> Vec<u8> {
                cdr::to_cdr(self)
            }
            /// Parses a CDR_LE or CDR_BE sample (header + payload).
            pub fn from_cdr(bytes: &[u8]) -> Result<Self, DeployError> {
                cdr::from_cdr(bytes)
            }
        }
    };
}
cdr_methods!(LowCmd);
cdr_methods!(LowState);
cdr_methods!(ImuState);

impl LowCmd {
    /// The C-struct image the CRC covers, `[1004]` bytes.
    pub fn c_layout(&self) -> [u8; 1004] {
        let mut b = [0u8; 1004];
        cdr::write_c_layout(self, &mut b);
        b
    }
    /// The SDK CRC32 of this command (over 250 words of the C layout; `crc` itself excluded).
    pub fn compute_crc(&self) -> u32 {
        sdk_crc(&self.c_layout())
    }
    /// Sets `crc` to [`LowCmd::compute_crc`]. Call after the last field change, before publishing.
    pub fn set_crc(&mut self) {
        self.crc = self.compute_crc();
    }
}

impl LowState {
    /// The C-struct image the CRC covers, `[2092]` bytes.
    pub fn c_layout(&self) -> [u8; 2092] {
        let mut b = [0u8; 2092];
        cdr::write_c_layout(self, &mut b);
        b
    }
    /// The SDK CRC32 of this state (over 522 words of the C layout; `crc` itself excluded).
    pub fn compute_crc(&self) -> u32 {
        sdk_crc(&self.c_layout())
    }
    /// Sets `crc` to [`LowState::compute_crc`] (what the robot / the C++ sim does).
    pub fn set_crc(&mut self) {
        self.crc = self.compute_crc();
    }
    /// Whether `crc` matches the content.
    pub fn crc_valid(&self) -> bool {
        self.crc == self.compute_crc()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A command with every field distinct and non-zero.
    fn sample_cmd() -> LowCmd {
        let mut c = LowCmd {
            mode_pr: 1,
            mode_machine: 5,
            ..Default::default()
        };
        for (k, m) in c.motor_cmd.iter_mut().enumerate() {
            let f = k as f32;
            *m = MotorCmd {
                mode: k as u8 + 1,
                q: f + 0.1,
                dq: -f,
                tau: 0.5 * f,
                kp: 100.0 + f,
                kd: 2.0 + f,
                reserve: 7 * k as u32,
            };
        }
        c.reserve = [1, 2, 3, 4];
        c.set_crc();
        c
    }

    fn sample_state() -> LowState {
        let mut s = LowState {
            version: [3, 4],
            mode_pr: 0,
            mode_machine: 5,
            tick: 123_456,
            ..Default::default()
        };
        s.imu_state = ImuState {
            quaternion: [0.9, 0.1, -0.2, 0.3],
            gyroscope: [0.01, 0.02, 0.03],
            accelerometer: [0.1, 0.2, 9.81],
            rpy: [0.4, 0.5, 0.6],
            temperature: -12,
        };
        for (k, m) in s.motor_state.iter_mut().enumerate() {
            let f = k as f32;
            *m = MotorState {
                mode: k as u8,
                q: 0.01 * f,
                dq: -0.1 * f,
                ddq: f,
                tau_est: 2.0 * f,
                temperature: [30 + k as i16, -(k as i16)],
                vol: 48.5,
                sensor: [k as u32, 2 * k as u32],
                motorstate: k as u32 % 3,
                reserve: [9, 8, 7, k as u32],
            };
        }
        for (i, b) in s.wireless_remote.iter_mut().enumerate() {
            *b = 200 - i as u8;
        }
        s.reserve = [11, 12, 13, 14];
        s.set_crc();
        s
    }

    #[test]
    fn sizes_match_the_note() {
        assert_eq!(LowCmd::CDR_SIZE, 1004);
        assert_eq!(LowState::CDR_SIZE, 2092);
        assert_eq!(sample_cmd().to_cdr().len(), 4 + 1000);
        assert_eq!(sample_state().to_cdr().len(), 4 + 2088);
        assert_eq!(ImuState::ZERO.to_cdr().len(), 4 + 54);
        // The encoders' own byte counts equal the declared sizes in both layouts.
        let mut big = [0u8; 4096];
        for (layout, cmd_n, state_n) in
            [(cdr::Layout::Cdr, 1000, 2088), (cdr::Layout::C, 1004, 2092)]
        {
            let mut e = Enc::new(&mut big, layout);
            sample_cmd().encode(&mut e);
            e.end_struct();
            assert_eq!(e.pos(), cmd_n, "{layout:?}");
            let mut e = Enc::new(&mut big, layout);
            sample_state().encode(&mut e);
            e.end_struct();
            assert_eq!(e.pos(), state_n, "{layout:?}");
        }
    }

    #[test]
    fn cdr_round_trip() {
        let c = sample_cmd();
        assert_eq!(LowCmd::from_cdr(&c.to_cdr()).unwrap(), c);
        let s = sample_state();
        assert_eq!(LowState::from_cdr(&s.to_cdr()).unwrap(), s);
        let i = s.imu_state;
        assert_eq!(ImuState::from_cdr(&i.to_cdr()).unwrap(), i);
        // Trailing padding is ignored.
        let mut b = s.to_cdr();
        b.extend_from_slice(&[0, 0, 0]);
        assert_eq!(LowState::from_cdr(&b).unwrap(), s);
    }

    #[test]
    fn cdr_header_and_offsets_match_the_note() {
        let c = sample_cmd();
        let b = c.to_cdr();
        assert_eq!(&b[..4], &[0x00, 0x01, 0x00, 0x00]);
        let p = &b[4..]; // offsets are relative to the payload
        assert_eq!((p[0], p[1]), (1, 5));
        assert_eq!(p[2], 1, "motor_cmd[0].mode at 2");
        assert_eq!(
            f32::from_le_bytes(p[4..8].try_into().unwrap()),
            0.1,
            "motor_cmd[0].q at 4"
        );
        for k in 1..NUM_MOTORS {
            assert_eq!(p[28 * k], k as u8 + 1, "motor_cmd[{k}].mode at 28k");
        }
        assert_eq!(
            u32::from_le_bytes(p[980..984].try_into().unwrap()),
            1,
            "reserve at 980"
        );
        assert_eq!(
            u32::from_le_bytes(p[996..1000].try_into().unwrap()),
            c.crc,
            "crc at 996"
        );

        let s = sample_state();
        let b = s.to_cdr();
        let p = &b[4..];
        assert_eq!(
            u32::from_le_bytes(p[12..16].try_into().unwrap()),
            123_456,
            "tick at 12"
        );
        assert_eq!(
            f32::from_le_bytes(p[16..20].try_into().unwrap()),
            0.9,
            "imu quaternion at 16"
        );
        assert_eq!(
            i16::from_le_bytes(p[68..70].try_into().unwrap()),
            -12,
            "imu temperature at 68..70"
        );
        assert_eq!(
            f32::from_le_bytes(p[72..76].try_into().unwrap()),
            0.0,
            "motor_state[0].q at 72"
        );
        for k in 1..NUM_MOTORS {
            assert_eq!(p[68 + 56 * k], k as u8, "motor_state[{k}].mode at 68+56k");
            assert_eq!(
                f32::from_le_bytes(p[72 + 56 * k..76 + 56 * k].try_into().unwrap()),
                0.01 * k as f32
            );
        }
        assert_eq!(p[2028], 200, "wireless_remote at 2028");
        assert_eq!(
            u32::from_le_bytes(p[2084..2088].try_into().unwrap()),
            s.crc,
            "crc at 2084"
        );
    }

    #[test]
    fn c_layout_offsets_match_the_note() {
        let c = sample_cmd();
        let b = c.c_layout();
        assert_eq!(
            (b[0], b[1], b[2], b[3]),
            (1, 5, 0, 0),
            "2 pad bytes after mode_machine"
        );
        for k in 0..NUM_MOTORS {
            assert_eq!(b[4 + 28 * k], k as u8 + 1, "motor_cmd[{k}].mode at 4+28k");
        }
        assert_eq!(
            u32::from_le_bytes(b[984..988].try_into().unwrap()),
            1,
            "reserve at 984"
        );
        assert_eq!(
            u32::from_le_bytes(b[1000..1004].try_into().unwrap()),
            c.crc,
            "crc at 1000"
        );

        let s = sample_state();
        let b = s.c_layout();
        assert_eq!(
            f32::from_le_bytes(b[16..20].try_into().unwrap()),
            0.9,
            "imu at 16"
        );
        assert_eq!(i16::from_le_bytes(b[68..70].try_into().unwrap()), -12);
        assert_eq!((b[70], b[71]), (0, 0), "2 pad bytes after imu temperature");
        for k in 0..NUM_MOTORS {
            assert_eq!(b[72 + 56 * k], k as u8, "motor_state[{k}].mode at 72+56k");
        }
        assert_eq!(b[2032], 200, "wireless_remote at 2032");
        assert_eq!(
            u32::from_le_bytes(b[2088..2092].try_into().unwrap()),
            s.crc,
            "crc at 2088"
        );
    }

    #[test]
    fn crc_known_vectors() {
        assert_eq!(LowCmd::default().compute_crc(), 0xfe17_2f9f);
        assert_eq!(LowState::default().compute_crc(), 0xd64b_b04a);
        // The crc field itself is not covered.
        let mut c = LowCmd {
            crc: 0xdead_beef,
            ..Default::default()
        };
        assert_eq!(c.compute_crc(), 0xfe17_2f9f);
        c.set_crc();
        assert_eq!(c.crc, 0xfe17_2f9f);
    }

    #[test]
    fn crc_detects_changes_and_validates_states() {
        let mut s = sample_state();
        assert!(s.crc_valid());
        s.motor_state[7].q += 1e-3;
        assert!(!s.crc_valid());
        s.set_crc();
        assert!(s.crc_valid());
        s.wireless_remote[39] ^= 1; // the last covered bytes before `reserve`
        assert!(!s.crc_valid());
        assert!(
            !LowState::default().crc_valid(),
            "crc 0 is not the CRC of the zero state"
        );
        let mut c = sample_cmd();
        let before = c.crc;
        c.reserve[3] = 99; // last covered word
        assert_ne!(c.compute_crc(), before);
    }

    #[test]
    fn cdr_big_endian_and_errors() {
        // Build a CDR_BE sample by byte-swapping every primitive of the LE payload: re-encode by hand.
        let i = ImuState {
            quaternion: [1.0, 2.0, 3.0, 4.0],
            temperature: -3,
            ..ImuState::ZERO
        };
        let le = i.to_cdr();
        let mut be = vec![0x00, 0x00, 0x00, 0x00];
        for w in le[4..56].chunks_exact(4) {
            be.extend(w.iter().rev());
        }
        be.extend(le[56..58].iter().rev());
        assert_eq!(ImuState::from_cdr(&be).unwrap(), i);

        let b = sample_cmd().to_cdr();
        match LowCmd::from_cdr(&b[..1003]) {
            Err(DeployError::CdrTooShort {
                needed: 1004,
                got: 1003,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        let mut bad = b.clone();
        bad[1] = 0x03; // PL_CDR_LE
        let e = LowCmd::from_cdr(&bad).unwrap_err();
        assert!(e.to_string().contains("LowCmd_"), "{e}");
        let mut small = [0u8; 100];
        assert!(matches!(
            sample_cmd().write_cdr(&mut small),
            Err(DeployError::BufferTooSmall { needed: 1004, .. })
        ));
    }
}
