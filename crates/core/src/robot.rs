//! The Unitree G1 (29 DoF) as every crate of haic sees it.
//!
//! **The canonical joint order** is [`JOINT_NAMES`]: Unitree's SDK motor order (legs left then
//! right, waist yaw/roll/pitch, arms left then right including the wrists). It equals the hinge
//! order of the public MJCF models and the `joint_names` of the HAIC clips, so one index means the
//! same joint in the simulator, in a clip, in a policy's action and on the robot's `LowCmd`.
//! Every `[29]` array in this project is in this order unless its doc comment says otherwise.
//!
//! Sources for the figures (facts, not code):
//! * kinematics, masses, inertias, joint ranges: mjlab's `g1.xml` (Apache-2.0), itself from
//!   Unitree's `g1_29dof_rev_1_0` URDF;
//! * effort limits, velocity limits and rotor armatures: mjlab `g1_constants.py` / BeyondMimic
//!   (motor types 7520-14, 7520-22, 5020, 4010; ankles and waist roll/pitch are two 5020s);
//! * PD gains: the HAIC paper's appendix table "PD controller gains for the G1 Humanoid"
//!   (kp = armature·ω², kd = 2ζ·armature·ω with ω = 2π·10 Hz, ζ = 2, as in BeyondMimic).

pub mod geometry;
pub mod model;

/// Number of actuated joints.
pub const NUM_JOINTS: usize = 29;
/// Number of joints the policy commands: all but the six wrist joints (paper, "Action Space").
pub const NUM_ACTIONS: usize = 23;
/// Canonical index of the first upper-body joint (`waist_yaw_joint`): joints `12..29` are the
/// waist, arms and wrists, `0..12` the legs.
pub const UPPER_BODY_FIRST_JOINT: usize = 12;
/// Number of robot bodies a clip tracks (`body_names[..28]`): pelvis, 12 leg links, torso, 14 arm links.
pub const NUM_TRACKED_BODIES: usize = 28;

/// The canonical joint order (Unitree SDK order). `[29]`.
pub const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "left_hip_pitch_joint",
    "left_hip_roll_joint",
    "left_hip_yaw_joint",
    "left_knee_joint",
    "left_ankle_pitch_joint",
    "left_ankle_roll_joint",
    "right_hip_pitch_joint",
    "right_hip_roll_joint",
    "right_hip_yaw_joint",
    "right_knee_joint",
    "right_ankle_pitch_joint",
    "right_ankle_roll_joint",
    "waist_yaw_joint",
    "waist_roll_joint",
    "waist_pitch_joint",
    "left_shoulder_pitch_joint",
    "left_shoulder_roll_joint",
    "left_shoulder_yaw_joint",
    "left_elbow_joint",
    "left_wrist_roll_joint",
    "left_wrist_pitch_joint",
    "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint",
    "right_shoulder_roll_joint",
    "right_shoulder_yaw_joint",
    "right_elbow_joint",
    "right_wrist_roll_joint",
    "right_wrist_pitch_joint",
    "right_wrist_yaw_joint",
];

/// The 28 tracked robot bodies, in the order of the clips' `body_names`. `[28]`.
pub const TRACKED_BODY_NAMES: [&str; NUM_TRACKED_BODIES] = [
    "pelvis",
    "left_hip_pitch_link",
    "left_hip_roll_link",
    "left_hip_yaw_link",
    "left_knee_link",
    "left_ankle_pitch_link",
    "left_ankle_roll_link",
    "right_hip_pitch_link",
    "right_hip_roll_link",
    "right_hip_yaw_link",
    "right_knee_link",
    "right_ankle_pitch_link",
    "right_ankle_roll_link",
    "torso_link",
    "left_shoulder_pitch_link",
    "left_shoulder_roll_link",
    "left_shoulder_yaw_link",
    "left_elbow_link",
    "left_wrist_roll_link",
    "left_wrist_pitch_link",
    "left_wrist_yaw_link",
    "right_shoulder_pitch_link",
    "right_shoulder_roll_link",
    "right_shoulder_yaw_link",
    "right_elbow_link",
    "right_wrist_roll_link",
    "right_wrist_pitch_link",
    "right_wrist_yaw_link",
];

/// Indices (canonical order) of the six wrist joints that the policy does not command.
pub const WRIST_JOINTS: [usize; 6] = [19, 20, 21, 26, 27, 28];

/// Indices (canonical order) of the 23 commanded joints, in the order of the action vector. `[23]`.
pub const ACTION_JOINTS: [usize; NUM_ACTIONS] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 22, 23, 24, 25,
];

/// Motor families of the G1 and their published constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motor {
    /// 7520-14: hip pitch, hip yaw, waist yaw.
    M7520_14,
    /// 7520-22: hip roll, knee.
    M7520_22,
    /// 5020: shoulders, elbow (and wrist roll in BeyondMimic).
    M5020,
    /// Two 5020s through a linkage: ankles, waist roll and pitch.
    Dual5020,
    /// 4010: wrist pitch and yaw.
    M4010,
}

impl Motor {
    /// Reflected rotor inertia, kg·m² (mjlab `g1_constants.py`).
    pub const fn armature(self) -> f64 {
        match self {
            Motor::M7520_14 => 0.010_177_520,
            Motor::M7520_22 => 0.025_101_925,
            Motor::M5020 => 0.003_609_725,
            Motor::Dual5020 => 2.0 * 0.003_609_725,
            Motor::M4010 => 0.004_250_000,
        }
    }
    /// Peak torque, N·m (Unitree G1 spec; mjlab `g1_constants.py`).
    pub const fn effort_limit_nm(self) -> f64 {
        match self {
            Motor::M7520_14 => 88.0,
            Motor::M7520_22 => 139.0,
            Motor::M5020 => 25.0,
            Motor::Dual5020 => 50.0,
            Motor::M4010 => 5.0,
        }
    }
    /// Velocity limit, rad/s (mjlab `g1_constants.py`).
    pub const fn velocity_limit_rad_s(self) -> f64 {
        match self {
            Motor::M7520_14 => 32.0,
            Motor::M7520_22 => 20.0,
            Motor::M5020 | Motor::Dual5020 => 37.0,
            Motor::M4010 => 22.0,
        }
    }
}

/// The motor driving each joint, canonical order. `[29]`.
///
/// Wrist roll: Unitree's hardware uses a 5020 there, but its effort (25 N·m) is what matters for
/// the limits; its gains follow the paper's table (see [`PD_GAINS`]).
pub const JOINT_MOTORS: [Motor; NUM_JOINTS] = {
    use Motor::*;
    [
        M7520_14, M7520_22, M7520_14, M7520_22, Dual5020, Dual5020, // left leg
        M7520_14, M7520_22, M7520_14, M7520_22, Dual5020, Dual5020, // right leg
        M7520_14, Dual5020, Dual5020, // waist yaw, roll, pitch
        M5020, M5020, M5020, M5020, M5020, M4010, M4010, // left arm
        M5020, M5020, M5020, M5020, M5020, M4010, M4010, // right arm
    ]
};

/// Stiffness and damping of one joint's PD loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGain {
    /// N·m/rad
    pub kp: f64,
    /// N·m·s/rad
    pub kd: f64,
}

const fn pd(kp: f64, kd: f64) -> PdGain {
    PdGain { kp, kd }
}

/// The paper's PD gains (appendix table "PD controller gains for the G1 Humanoid"), canonical
/// order. `[29]`.
///
/// The table lists hip pitch/yaw 40.18/2.558, hip roll and knee 99.10/6.309, ankles 28.50/1.814,
/// waist yaw 40.18/2.558, waist roll/pitch 28.50/1.814, shoulders and elbow 14.25/0.9072, and
/// "wrist roll/pitch" 16.78/1.068. Wrist yaw is not listed; it is the same 4010 motor as wrist
/// pitch, so it gets 16.78/1.068 too.
pub const PD_GAINS: [PdGain; NUM_JOINTS] = {
    let hip_py = pd(40.18, 2.558);
    let hip_r = pd(99.10, 6.309);
    let knee = pd(99.10, 6.309);
    let ankle = pd(28.50, 1.814);
    let waist_y = pd(40.18, 2.558);
    let waist_rp = pd(28.50, 1.814);
    let arm = pd(14.25, 0.9072);
    let wrist = pd(16.78, 1.068);
    [
        hip_py, hip_r, hip_py, knee, ankle, ankle, // left leg
        hip_py, hip_r, hip_py, knee, ankle, ankle, // right leg
        waist_y, waist_rp, waist_rp, // waist
        arm, arm, arm, arm, wrist, wrist, wrist, // left arm
        arm, arm, arm, arm, wrist, wrist, wrist, // right arm
    ]
};

/// Default (nominal standing) joint positions, rad, canonical order. `[29]`.
///
/// Knees slightly bent, as in HDMI's and BeyondMimic's G1 init pose: hip pitch −0.312, knee 0.669,
/// ankle pitch −0.363, shoulder pitch 0.2, shoulder roll ±0.2, elbow 0.6.
pub const DEFAULT_JOINT_POS: [f64; NUM_JOINTS] = [
    -0.312, 0.0, 0.0, 0.669, -0.363, 0.0, // left leg
    -0.312, 0.0, 0.0, 0.669, -0.363, 0.0, // right leg
    0.0, 0.0, 0.0, // waist
    0.2, 0.2, 0.0, 0.6, 0.0, 0.0, 0.0, // left arm
    0.2, -0.2, 0.0, 0.6, 0.0, 0.0, 0.0, // right arm
];

/// Pelvis height above flat ground in the default pose, m (HDMI init pose).
pub const DEFAULT_PELVIS_HEIGHT_M: f64 = 0.76;

/// Index of a joint name in the canonical order.
pub fn joint_index(name: &str) -> Option<usize> {
    JOINT_NAMES.iter().position(|n| *n == name)
}

/// Index of a tracked body name in the clip order.
pub fn tracked_body_index(name: &str) -> Option<usize> {
    TRACKED_BODY_NAMES.iter().position(|n| *n == name)
}

/// Action scale per commanded joint for the `default + scale·a` mapping, rad per unit action,
/// in action order `[23]`: 0.25 · effort / kp (BeyondMimic's rule).
pub fn beyondmimic_action_scale() -> [f64; NUM_ACTIONS] {
    let mut s = [0.0; NUM_ACTIONS];
    for (a, &j) in ACTION_JOINTS.iter().enumerate() {
        s[a] = 0.25 * JOINT_MOTORS[j].effort_limit_nm() / PD_GAINS[j].kp;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_joints_are_the_non_wrist_joints_in_order() {
        let expected: Vec<usize> = (0..NUM_JOINTS)
            .filter(|j| !WRIST_JOINTS.contains(j))
            .collect();
        assert_eq!(ACTION_JOINTS.to_vec(), expected);
        for &j in &WRIST_JOINTS {
            assert!(JOINT_NAMES[j].contains("wrist"), "{}", JOINT_NAMES[j]);
        }
    }

    #[test]
    fn gains_follow_the_armature_rule_within_the_tables_rounding() {
        // kp = a·ω², kd = 2ζ·a·ω, ω = 2π·10 Hz, ζ = 2, for every joint whose motor the table follows.
        let w = 2.0 * std::f64::consts::PI * 10.0;
        for j in 0..NUM_JOINTS {
            if WRIST_JOINTS.contains(&j) {
                continue; // the paper gives the 4010 value to wrist roll as well
            }
            let a = JOINT_MOTORS[j].armature();
            let (kp, kd) = (a * w * w, 4.0 * a * w);
            assert!(
                (PD_GAINS[j].kp - kp).abs() / kp < 2e-3,
                "{} kp {} vs {}",
                JOINT_NAMES[j],
                PD_GAINS[j].kp,
                kp
            );
            assert!(
                (PD_GAINS[j].kd - kd).abs() / kd < 2e-3,
                "{} kd {} vs {}",
                JOINT_NAMES[j],
                PD_GAINS[j].kd,
                kd
            );
        }
    }

    #[test]
    fn names_are_unique_and_indexed() {
        for (i, n) in JOINT_NAMES.iter().enumerate() {
            assert_eq!(joint_index(n), Some(i));
        }
        for (i, n) in TRACKED_BODY_NAMES.iter().enumerate() {
            assert_eq!(tracked_body_index(n), Some(i));
        }
        assert_eq!(joint_index("nope"), None);
    }
}
