//! The G1 29-DoF kinematic tree, inertias and collision primitives, as data.
//!
//! `haic-sim` turns this description into MJCF; nothing here depends on MuJoCo.
//!
//! Sources (facts): body frames, inertials and joint ranges are those of Unitree's
//! `g1_29dof_rev_1_0` model as published in mjlab's `g1.xml` (Apache-2.0) — the same numbers as the
//! HAIC authors' scene `g1_29dof_rev_1_0.xml`. The collision primitives in [`COLLIDERS`] are our own:
//! a box sole per foot (flat stance, up to four contacts on a plane) and capsules/spheres on pelvis,
//! torso, head and every limb, sized to the link envelopes, so that a fall lands on the body.
//!
//! Frames follow MJCF conventions: `pos_m`/`quat` place a body in its parent's frame; quaternions
//! are `[w, x, y, z]`.

/// A hinge joint between a body and its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hinge {
    /// Unitree joint name (canonical order in [`super::JOINT_NAMES`]).
    pub name: &'static str,
    /// Rotation axis in the body frame, unit vector.
    pub axis: [f64; 3],
    /// Position limits `[lower, upper]`, rad.
    pub range_rad: [f64; 2],
}

/// One rigid body of the tree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodySpec {
    /// Unitree link name.
    pub name: &'static str,
    /// Parent body name; `None` for the floating base (pelvis).
    pub parent: Option<&'static str>,
    /// Body frame origin in the parent frame, m.
    pub pos_m: [f64; 3],
    /// Body frame orientation in the parent frame, `[w, x, y, z]`.
    pub quat: [f64; 4],
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the body frame, m.
    pub com_m: [f64; 3],
    /// Orientation of the principal axes of inertia in the body frame, `[w, x, y, z]`.
    pub inertia_quat: [f64; 4],
    /// Principal moments of inertia about the centre of mass, kg·m².
    pub diag_inertia_kg_m2: [f64; 3],
    /// The hinge to the parent; `None` for the pelvis (it gets a free joint).
    pub joint: Option<Hinge>,
}

/// Primitive collision shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Sphere of `radius_m` centred at `center_m` (body frame).
    Sphere { center_m: [f64; 3], radius_m: f64 },
    /// Capsule of `radius_m` around the segment `from_m`–`to_m` (body frame).
    Capsule {
        from_m: [f64; 3],
        to_m: [f64; 3],
        radius_m: f64,
    },
    /// Axis-aligned box (body frame) with centre `center_m` and half extents `half_m`.
    Box {
        center_m: [f64; 3],
        half_m: [f64; 3],
    },
}

/// A named collision primitive attached to a body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collider {
    /// Geom name, unique in the model (`<body-ish>_collision`).
    pub name: &'static str,
    /// Body it is attached to.
    pub body: &'static str,
    /// Its shape.
    pub shape: Shape,
}

#[allow(clippy::approx_constant)] // published joint ranges, not approximations of π
/// Bodies in MJCF (depth-first) order: pelvis, left leg, right leg, waist, torso, left arm, right
/// arm. Hinges appear in the canonical joint order. 30 bodies, 29 hinges.
pub const BODIES: [BodySpec; 30] = [
    BodySpec {
        name: "pelvis",
        parent: None,
        pos_m: [0.0, 0.0, 0.793],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 3.813,
        com_m: [0.0, 0.0, -0.07605],
        inertia_quat: [1.0, 0.0, -0.000399148, 0.0],
        diag_inertia_kg_m2: [0.010549, 0.0093089, 0.0079184],
        joint: None,
    },
    BodySpec {
        name: "left_hip_pitch_link",
        parent: Some("pelvis"),
        pos_m: [0.0, 0.064452, -0.1027],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 1.35,
        com_m: [0.002741, 0.047791, -0.02606],
        inertia_quat: [0.954862, 0.293964, 0.0302556, 0.030122],
        diag_inertia_kg_m2: [0.00181517, 0.00153422, 0.00116212],
        joint: Some(Hinge {
            name: "left_hip_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-2.5307, 2.8798],
        }),
    },
    BodySpec {
        name: "left_hip_roll_link",
        parent: Some("left_hip_pitch_link"),
        pos_m: [0.0, 0.052, -0.030465],
        quat: [0.996179, 0.0, -0.0873386, 0.0],
        mass_kg: 1.52,
        com_m: [0.029812, -0.001045, -0.087934],
        inertia_quat: [0.977808, -1.97119e-05, 0.205576, -0.0403793],
        diag_inertia_kg_m2: [0.00254986, 0.00241169, 0.00148755],
        joint: Some(Hinge {
            name: "left_hip_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-0.5236, 2.9671],
        }),
    },
    BodySpec {
        name: "left_hip_yaw_link",
        parent: Some("left_hip_roll_link"),
        pos_m: [0.025001, 0.0, -0.12412],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 1.702,
        com_m: [-0.057709, -0.010981, -0.15078],
        inertia_quat: [0.600598, 0.15832, 0.223482, 0.751181],
        diag_inertia_kg_m2: [0.00776166, 0.00717575, 0.00160139],
        joint: Some(Hinge {
            name: "left_hip_yaw_joint",
            axis: [0.0, 0.0, 1.0],
            range_rad: [-2.7576, 2.7576],
        }),
    },
    BodySpec {
        name: "left_knee_link",
        parent: Some("left_hip_yaw_link"),
        pos_m: [-0.078273, 0.0021489, -0.17734],
        quat: [0.996179, 0.0, 0.0873386, 0.0],
        mass_kg: 1.932,
        com_m: [0.005457, 0.003964, -0.12074],
        inertia_quat: [0.923418, -0.0327699, 0.0158246, 0.382067],
        diag_inertia_kg_m2: [0.0113804, 0.0112778, 0.00146458],
        joint: Some(Hinge {
            name: "left_knee_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-0.087267, 2.8798],
        }),
    },
    BodySpec {
        name: "left_ankle_pitch_link",
        parent: Some("left_knee_link"),
        pos_m: [0.0, -9.4445e-05, -0.30001],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.074,
        com_m: [-0.007269, 0.0, 0.011137],
        inertia_quat: [0.603053, 0.369225, 0.369225, 0.603053],
        diag_inertia_kg_m2: [1.89e-05, 1.40805e-05, 6.9195e-06],
        joint: Some(Hinge {
            name: "left_ankle_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-0.87267, 0.5236],
        }),
    },
    BodySpec {
        name: "left_ankle_roll_link",
        parent: Some("left_ankle_pitch_link"),
        pos_m: [0.0, 0.0, -0.017558],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.608,
        com_m: [0.026505, 0.0, -0.016425],
        inertia_quat: [-0.000481092, 0.728482, -0.000618967, 0.685065],
        diag_inertia_kg_m2: [0.00167218, 0.0016161, 0.000217621],
        joint: Some(Hinge {
            name: "left_ankle_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-0.2618, 0.2618],
        }),
    },
    BodySpec {
        name: "right_hip_pitch_link",
        parent: Some("pelvis"),
        pos_m: [0.0, -0.064452, -0.1027],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 1.35,
        com_m: [0.002741, -0.047791, -0.02606],
        inertia_quat: [0.954862, -0.293964, 0.0302556, -0.030122],
        diag_inertia_kg_m2: [0.00181517, 0.00153422, 0.00116212],
        joint: Some(Hinge {
            name: "right_hip_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-2.5307, 2.8798],
        }),
    },
    BodySpec {
        name: "right_hip_roll_link",
        parent: Some("right_hip_pitch_link"),
        pos_m: [0.0, -0.052, -0.030465],
        quat: [0.996179, 0.0, -0.0873386, 0.0],
        mass_kg: 1.52,
        com_m: [0.029812, 0.001045, -0.087934],
        inertia_quat: [0.977808, 1.97119e-05, 0.205576, 0.0403793],
        diag_inertia_kg_m2: [0.00254986, 0.00241169, 0.00148755],
        joint: Some(Hinge {
            name: "right_hip_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-2.9671, 0.5236],
        }),
    },
    BodySpec {
        name: "right_hip_yaw_link",
        parent: Some("right_hip_roll_link"),
        pos_m: [0.025001, 0.0, -0.12412],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 1.702,
        com_m: [-0.057709, 0.010981, -0.15078],
        inertia_quat: [0.751181, 0.223482, 0.15832, 0.600598],
        diag_inertia_kg_m2: [0.00776166, 0.00717575, 0.00160139],
        joint: Some(Hinge {
            name: "right_hip_yaw_joint",
            axis: [0.0, 0.0, 1.0],
            range_rad: [-2.7576, 2.7576],
        }),
    },
    BodySpec {
        name: "right_knee_link",
        parent: Some("right_hip_yaw_link"),
        pos_m: [-0.078273, -0.0021489, -0.17734],
        quat: [0.996179, 0.0, 0.0873386, 0.0],
        mass_kg: 1.932,
        com_m: [0.005457, -0.003964, -0.12074],
        inertia_quat: [0.923439, 0.0345276, 0.0116333, -0.382012],
        diag_inertia_kg_m2: [0.011374, 0.0112843, 0.00146452],
        joint: Some(Hinge {
            name: "right_knee_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-0.087267, 2.8798],
        }),
    },
    BodySpec {
        name: "right_ankle_pitch_link",
        parent: Some("right_knee_link"),
        pos_m: [0.0, 9.4445e-05, -0.30001],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.074,
        com_m: [-0.007269, 0.0, 0.011137],
        inertia_quat: [0.603053, 0.369225, 0.369225, 0.603053],
        diag_inertia_kg_m2: [1.89e-05, 1.40805e-05, 6.9195e-06],
        joint: Some(Hinge {
            name: "right_ankle_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-0.87267, 0.5236],
        }),
    },
    BodySpec {
        name: "right_ankle_roll_link",
        parent: Some("right_ankle_pitch_link"),
        pos_m: [0.0, 0.0, -0.017558],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.608,
        com_m: [0.026505, 0.0, -0.016425],
        inertia_quat: [0.000481092, 0.728482, 0.000618967, 0.685065],
        diag_inertia_kg_m2: [0.00167218, 0.0016161, 0.000217621],
        joint: Some(Hinge {
            name: "right_ankle_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-0.2618, 0.2618],
        }),
    },
    BodySpec {
        name: "waist_yaw_link",
        parent: Some("pelvis"),
        pos_m: [0.0, 0.0, 0.0],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.214,
        com_m: [0.003494, 0.000233, 0.018034],
        inertia_quat: [0.289697, 0.591001, -0.337795, 0.672821],
        diag_inertia_kg_m2: [0.000163531, 0.000107714, 0.000102205],
        joint: Some(Hinge {
            name: "waist_yaw_joint",
            axis: [0.0, 0.0, 1.0],
            range_rad: [-2.618, 2.618],
        }),
    },
    BodySpec {
        name: "waist_roll_link",
        parent: Some("waist_yaw_link"),
        pos_m: [-0.0039635, 0.0, 0.044],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.086,
        com_m: [0.0, 2.3e-05, 0.0],
        inertia_quat: [0.5, 0.5, -0.5, 0.5],
        diag_inertia_kg_m2: [8.245e-06, 7.079e-06, 6.339e-06],
        joint: Some(Hinge {
            name: "waist_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-0.52, 0.52],
        }),
    },
    BodySpec {
        name: "torso_link",
        parent: Some("waist_roll_link"),
        pos_m: [0.0, 0.0, 0.0],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 7.818,
        com_m: [0.00203158, 0.000339683, 0.184568],
        inertia_quat: [0.999803, -6.03319e-05, 0.0198256, 0.00131986],
        diag_inertia_kg_m2: [0.121847, 0.109825, 0.0273735],
        joint: Some(Hinge {
            name: "waist_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-0.52, 0.52],
        }),
    },
    BodySpec {
        name: "left_shoulder_pitch_link",
        parent: Some("torso_link"),
        pos_m: [0.0039563, 0.10022, 0.24778],
        quat: [0.990264, 0.139201, 1.38722e-05, -9.86868e-05],
        mass_kg: 0.718,
        com_m: [0.0, 0.035892, -0.011628],
        inertia_quat: [0.654152, 0.0130458, -0.326267, 0.68225],
        diag_inertia_kg_m2: [0.000465864, 0.000432842, 0.000406394],
        joint: Some(Hinge {
            name: "left_shoulder_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-3.0892, 2.6704],
        }),
    },
    BodySpec {
        name: "left_shoulder_roll_link",
        parent: Some("left_shoulder_pitch_link"),
        pos_m: [0.0, 0.038, -0.013831],
        quat: [0.990268, -0.139172, 0.0, 0.0],
        mass_kg: 0.643,
        com_m: [-0.000227, 0.00727, -0.063243],
        inertia_quat: [0.701256, -0.0196223, -0.00710317, 0.712604],
        diag_inertia_kg_m2: [0.000691311, 0.000618011, 0.000388977],
        joint: Some(Hinge {
            name: "left_shoulder_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-1.5882, 2.2515],
        }),
    },
    BodySpec {
        name: "left_shoulder_yaw_link",
        parent: Some("left_shoulder_roll_link"),
        pos_m: [0.0, 0.00624, -0.1032],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.734,
        com_m: [0.010773, -0.002949, -0.072009],
        inertia_quat: [0.716879, -0.0964829, -0.0679942, 0.687134],
        diag_inertia_kg_m2: [0.00106187, 0.00103217, 0.000400661],
        joint: Some(Hinge {
            name: "left_shoulder_yaw_joint",
            axis: [0.0, 0.0, 1.0],
            range_rad: [-2.618, 2.618],
        }),
    },
    BodySpec {
        name: "left_elbow_link",
        parent: Some("left_shoulder_yaw_link"),
        pos_m: [0.015783, 0.0, -0.080518],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.6,
        com_m: [0.064956, 0.004454, -0.010062],
        inertia_quat: [0.541765, 0.636132, 0.388821, 0.388129],
        diag_inertia_kg_m2: [0.000443035, 0.000421612, 0.000259353],
        joint: Some(Hinge {
            name: "left_elbow_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-1.0472, 2.0944],
        }),
    },
    BodySpec {
        name: "left_wrist_roll_link",
        parent: Some("left_elbow_link"),
        pos_m: [0.1, 0.00188791, -0.01],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.085445,
        com_m: [0.0171394, 0.000537591, 4.8864e-07],
        inertia_quat: [0.575338, 0.411667, -0.574906, 0.411094],
        diag_inertia_kg_m2: [5.48211e-05, 4.96646e-05, 3.57798e-05],
        joint: Some(Hinge {
            name: "left_wrist_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-1.97222, 1.97222],
        }),
    },
    BodySpec {
        name: "left_wrist_pitch_link",
        parent: Some("left_wrist_roll_link"),
        pos_m: [0.038, 0.0, 0.0],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.48405,
        com_m: [0.0229999, -0.00111685, -0.00111658],
        inertia_quat: [0.249998, 0.661363, 0.293036, 0.643608],
        diag_inertia_kg_m2: [0.000430353, 0.000429873, 0.000164648],
        joint: Some(Hinge {
            name: "left_wrist_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-1.61443, 1.61443],
        }),
    },
    BodySpec {
        name: "left_wrist_yaw_link",
        parent: Some("left_wrist_pitch_link"),
        pos_m: [0.046, 0.0, 0.0],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.254576,
        com_m: [0.0708244, 0.000191745, 0.00161742],
        inertia_quat: [0.510571, 0.526295, 0.468078, 0.493188],
        diag_inertia_kg_m2: [0.000646113, 0.000559993, 0.000147566],
        joint: Some(Hinge {
            name: "left_wrist_yaw_joint",
            axis: [0.0, 0.0, 1.0],
            range_rad: [-1.61443, 1.61443],
        }),
    },
    BodySpec {
        name: "right_shoulder_pitch_link",
        parent: Some("torso_link"),
        pos_m: [0.0039563, -0.10021, 0.24778],
        quat: [0.990264, -0.139201, 1.38722e-05, 9.86868e-05],
        mass_kg: 0.718,
        com_m: [0.0, -0.035892, -0.011628],
        inertia_quat: [0.68225, -0.326267, 0.0130458, 0.654152],
        diag_inertia_kg_m2: [0.000465864, 0.000432842, 0.000406394],
        joint: Some(Hinge {
            name: "right_shoulder_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-3.0892, 2.6704],
        }),
    },
    BodySpec {
        name: "right_shoulder_roll_link",
        parent: Some("right_shoulder_pitch_link"),
        pos_m: [0.0, -0.038, -0.013831],
        quat: [0.990268, 0.139172, 0.0, 0.0],
        mass_kg: 0.643,
        com_m: [-0.000227, -0.00727, -0.063243],
        inertia_quat: [0.712604, -0.00710317, -0.0196223, 0.701256],
        diag_inertia_kg_m2: [0.000691311, 0.000618011, 0.000388977],
        joint: Some(Hinge {
            name: "right_shoulder_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-2.2515, 1.5882],
        }),
    },
    BodySpec {
        name: "right_shoulder_yaw_link",
        parent: Some("right_shoulder_roll_link"),
        pos_m: [0.0, -0.00624, -0.1032],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.734,
        com_m: [0.010773, 0.002949, -0.072009],
        inertia_quat: [0.687134, -0.0679942, -0.0964829, 0.716879],
        diag_inertia_kg_m2: [0.00106187, 0.00103217, 0.000400661],
        joint: Some(Hinge {
            name: "right_shoulder_yaw_joint",
            axis: [0.0, 0.0, 1.0],
            range_rad: [-2.618, 2.618],
        }),
    },
    BodySpec {
        name: "right_elbow_link",
        parent: Some("right_shoulder_yaw_link"),
        pos_m: [0.015783, 0.0, -0.080518],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.6,
        com_m: [0.064956, -0.004454, -0.010062],
        inertia_quat: [0.388129, 0.388821, 0.636132, 0.541765],
        diag_inertia_kg_m2: [0.000443035, 0.000421612, 0.000259353],
        joint: Some(Hinge {
            name: "right_elbow_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-1.0472, 2.0944],
        }),
    },
    BodySpec {
        name: "right_wrist_roll_link",
        parent: Some("right_elbow_link"),
        pos_m: [0.1, -0.00188791, -0.01],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.085445,
        com_m: [0.0171394, -0.000537591, 4.8864e-07],
        inertia_quat: [0.411667, 0.575338, -0.411094, 0.574906],
        diag_inertia_kg_m2: [5.48211e-05, 4.96646e-05, 3.57798e-05],
        joint: Some(Hinge {
            name: "right_wrist_roll_joint",
            axis: [1.0, 0.0, 0.0],
            range_rad: [-1.97222, 1.97222],
        }),
    },
    BodySpec {
        name: "right_wrist_pitch_link",
        parent: Some("right_wrist_roll_link"),
        pos_m: [0.038, 0.0, 0.0],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.48405,
        com_m: [0.0229999, 0.00111685, -0.00111658],
        inertia_quat: [0.643608, 0.293036, 0.661363, 0.249998],
        diag_inertia_kg_m2: [0.000430353, 0.000429873, 0.000164648],
        joint: Some(Hinge {
            name: "right_wrist_pitch_joint",
            axis: [0.0, 1.0, 0.0],
            range_rad: [-1.61443, 1.61443],
        }),
    },
    BodySpec {
        name: "right_wrist_yaw_link",
        parent: Some("right_wrist_pitch_link"),
        pos_m: [0.046, 0.0, 0.0],
        quat: [1.0, 0.0, 0.0, 0.0],
        mass_kg: 0.254576,
        com_m: [0.0708244, -0.000191745, 0.00161742],
        inertia_quat: [0.493188, 0.468078, 0.526295, 0.510571],
        diag_inertia_kg_m2: [0.000646113, 0.000559993, 0.000147566],
        joint: Some(Hinge {
            name: "right_wrist_yaw_joint",
            axis: [0.0, 0.0, 1.0],
            range_rad: [-1.61443, 1.61443],
        }),
    },
];

/// Height of the sole below the ankle-roll frame, m: the bottom face of the foot boxes.
pub const SOLE_BELOW_ANKLE_ROLL_M: f64 = 0.035;

const fn sphere(name: &'static str, body: &'static str, c: [f64; 3], r: f64) -> Collider {
    Collider {
        name,
        body,
        shape: Shape::Sphere {
            center_m: c,
            radius_m: r,
        },
    }
}
const fn capsule(
    name: &'static str,
    body: &'static str,
    a: [f64; 3],
    b: [f64; 3],
    r: f64,
) -> Collider {
    Collider {
        name,
        body,
        shape: Shape::Capsule {
            from_m: a,
            to_m: b,
            radius_m: r,
        },
    }
}
const fn cuboid(name: &'static str, body: &'static str, c: [f64; 3], h: [f64; 3]) -> Collider {
    Collider {
        name,
        body,
        shape: Shape::Box {
            center_m: c,
            half_m: h,
        },
    }
}

/// Our collision primitives. Left and right are mirror images in y.
///
/// Sizes: the foot box spans x ∈ [−0.065, 0.143] m, y ∈ ±0.037 m, z ∈ [−0.035, −0.010] m of the
/// ankle-roll frame (the G1 sole is about 0.21 × 0.075 m); thigh, shin and arm capsules follow the
/// segment from joint to joint, inset so neighbouring capsules barely overlap at the joints.
pub const COLLIDERS: [Collider; 19] = [
    capsule(
        "pelvis_collision",
        "pelvis",
        [0.0, -0.055, -0.075],
        [0.0, 0.055, -0.075],
        0.065,
    ),
    capsule(
        "left_thigh_collision",
        "left_hip_yaw_link",
        [-0.008, 0.0, -0.035],
        [-0.062, 0.001, -0.155],
        0.055,
    ),
    capsule(
        "right_thigh_collision",
        "right_hip_yaw_link",
        [-0.008, 0.0, -0.035],
        [-0.062, -0.001, -0.155],
        0.055,
    ),
    capsule(
        "left_shin_collision",
        "left_knee_link",
        [0.008, 0.0, -0.03],
        [0.008, 0.0, -0.245],
        0.045,
    ),
    capsule(
        "right_shin_collision",
        "right_knee_link",
        [0.008, 0.0, -0.03],
        [0.008, 0.0, -0.245],
        0.045,
    ),
    cuboid(
        "left_foot_collision",
        "left_ankle_roll_link",
        [0.039, 0.0, -0.0225],
        [0.104, 0.037, 0.0125],
    ),
    cuboid(
        "right_foot_collision",
        "right_ankle_roll_link",
        [0.039, 0.0, -0.0225],
        [0.104, 0.037, 0.0125],
    ),
    capsule(
        "torso_collision",
        "torso_link",
        [0.005, 0.0, 0.07],
        [0.005, 0.0, 0.23],
        0.095,
    ),
    sphere("head_collision", "torso_link", [0.005, 0.0, 0.425], 0.065),
    capsule(
        "left_upper_arm_collision",
        "left_shoulder_yaw_link",
        [0.0, 0.0, 0.04],
        [0.0, 0.0, -0.075],
        0.037,
    ),
    capsule(
        "right_upper_arm_collision",
        "right_shoulder_yaw_link",
        [0.0, 0.0, 0.04],
        [0.0, 0.0, -0.075],
        0.037,
    ),
    capsule(
        "left_forearm_collision",
        "left_elbow_link",
        [0.0, 0.0, -0.01],
        [0.085, 0.002, -0.01],
        0.033,
    ),
    capsule(
        "right_forearm_collision",
        "right_elbow_link",
        [0.0, 0.0, -0.01],
        [0.085, -0.002, -0.01],
        0.033,
    ),
    capsule(
        "left_wrist_collision",
        "left_wrist_pitch_link",
        [-0.005, 0.0, 0.0],
        [0.055, 0.0, 0.0],
        0.034,
    ),
    capsule(
        "right_wrist_collision",
        "right_wrist_pitch_link",
        [-0.005, 0.0, 0.0],
        [0.055, 0.0, 0.0],
        0.034,
    ),
    capsule(
        "left_hand_collision",
        "left_wrist_yaw_link",
        [0.065, 0.0, 0.0],
        [0.145, -0.015, 0.0],
        0.036,
    ),
    capsule(
        "right_hand_collision",
        "right_wrist_yaw_link",
        [0.065, 0.0, 0.0],
        [0.145, 0.015, 0.0],
        0.036,
    ),
    capsule(
        "left_hip_collision",
        "left_hip_roll_link",
        [0.02, 0.0, -0.005],
        [0.02, 0.0, -0.075],
        0.058,
    ),
    capsule(
        "right_hip_collision",
        "right_hip_roll_link",
        [0.02, 0.0, -0.005],
        [0.02, 0.0, -0.075],
        0.058,
    ),
];

/// Geom names of the end effectors whose contact with objects the contact reward reads.
pub const HAND_COLLIDERS: [&str; 2] = ["left_hand_collision", "right_hand_collision"];
/// The hands' collision shape: a task's `[sim] hand_shape` (`capsule`, the default, or `box`).
///
/// Both keep the geom names of [`HAND_COLLIDERS`] on the wrist-yaw links, so the contact reward,
/// the contact-lost rule and the grip read either one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HandShape {
    /// The capsules of [`COLLIDERS`] (ours): a point or line contact on a flat face.
    #[default]
    Capsule,
    /// The boxes of [`HAND_BOXES`]: a flat patch of up to four contacts on a flat face, as the
    /// authors' `…-eef_box-…` robot (HDMI's and HAIC's `robot_type`) trains with.
    Box,
}

impl HandShape {
    /// The spellings a task file accepts, for error messages: [`HandShape::name`] of each shape.
    pub const CHOICES: &'static str = "`capsule` or `box`";

    /// The spelling in a task file: `capsule` or `box`.
    pub fn name(self) -> &'static str {
        match self {
            HandShape::Capsule => "capsule",
            HandShape::Box => "box",
        }
    }

    /// Parses a task file's spelling; `None` for anything but `capsule` or `box`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "capsule" => Some(HandShape::Capsule),
            "box" => Some(HandShape::Box),
            _ => None,
        }
    }
}

/// Box hands, left then right (wrist-yaw link frame): the bounding box of Unitree's rubber-hand
/// mesh (`left_rubber_hand.STL` / `right_rubber_hand.STL` of mjlab's `g1.xml`, placed at
/// `0.0415 ±0.003 0` as there), measured by us: x ∈ [0.0415, 0.1733] m, y ∈ [−0.0449, 0.0217] m
/// (left; mirrored for the right), z ∈ [−0.043, 0.0634] m. The authors' `eef_box` sizes live in a
/// USD file we cannot read; this is the box that holds the hand they mesh.
pub const HAND_BOXES: [Collider; 2] = [
    cuboid(
        "left_hand_collision",
        "left_wrist_yaw_link",
        [0.1074, -0.0116, 0.0102],
        [0.0659, 0.0333, 0.0532],
    ),
    cuboid(
        "right_hand_collision",
        "right_wrist_yaw_link",
        [0.1074, 0.0116, 0.0102],
        [0.0659, 0.0333, 0.0532],
    ),
];

/// The robot's colliders with the hands of the given shape: [`COLLIDERS`] with its two hand
/// capsules replaced by [`HAND_BOXES`] for [`HandShape::Box`]. Same order and names either way.
pub fn colliders(hands: HandShape) -> [Collider; 19] {
    let mut out = COLLIDERS;
    if hands == HandShape::Box {
        for c in out.iter_mut() {
            if let Some(b) = HAND_BOXES.iter().find(|b| b.name == c.name) {
                *c = *b;
            }
        }
    }
    out
}

/// Geom names of the wrists, whose object contacts count as the hands' (the authors' contact
/// sensor is on the wrist-yaw link, whose wrist mesh collides with the cart's handle bar in the
/// push_cart clip's reference pose).
pub const WRIST_COLLIDERS: [&str; 2] = ["left_wrist_collision", "right_wrist_collision"];
/// Geom names of the feet.
pub const FOOT_COLLIDERS: [&str; 2] = ["left_foot_collision", "right_foot_collision"];

/// The body of a given name.
pub fn body(name: &str) -> Option<&'static BodySpec> {
    BODIES.iter().find(|b| b.name == name)
}

/// Joint ranges `[lower, upper]` in rad, canonical order. `[29]`.
pub fn joint_ranges_rad() -> [[f64; 2]; super::NUM_JOINTS] {
    let mut out = [[0.0; 2]; super::NUM_JOINTS];
    for (i, name) in super::JOINT_NAMES.iter().enumerate() {
        let h = BODIES
            .iter()
            .filter_map(|b| b.joint)
            .find(|h| h.name == *name)
            .expect("every canonical joint is in BODIES");
        out[i] = h.range_rad;
    }
    out
}

/// Total mass of the robot, kg.
pub fn total_mass_kg() -> f64 {
    BODIES.iter().map(|b| b.mass_kg).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{JOINT_NAMES, TRACKED_BODY_NAMES};

    #[test]
    fn hinges_come_in_canonical_order_and_parents_precede_children() {
        let hinges: Vec<&str> = BODIES
            .iter()
            .filter_map(|b| b.joint.map(|h| h.name))
            .collect();
        assert_eq!(hinges, JOINT_NAMES.to_vec());
        for (i, b) in BODIES.iter().enumerate() {
            if let Some(p) = b.parent {
                let pi = BODIES.iter().position(|x| x.name == p).unwrap();
                assert!(pi < i, "{} before its parent {}", b.name, p);
            }
        }
        for n in TRACKED_BODY_NAMES {
            assert!(body(n).is_some(), "{n}");
        }
    }

    #[test]
    fn box_hands_replace_the_two_hand_capsules_and_nothing_else() {
        assert_eq!(colliders(HandShape::Capsule), COLLIDERS);
        let boxed = colliders(HandShape::Box);
        let mut changed = Vec::new();
        for (a, b) in COLLIDERS.iter().zip(boxed.iter()) {
            assert_eq!((a.name, a.body), (b.name, b.body));
            if a != b {
                changed.push(b.name);
                assert!(matches!(b.shape, Shape::Box { .. }), "{}", b.name);
            }
        }
        assert_eq!(changed, HAND_COLLIDERS.to_vec());
        // Mirror images in y; the box spans the mesh's measured x range 0.0415..0.1733 m.
        let (
            Shape::Box {
                center_m: l,
                half_m: hl,
            },
            Shape::Box {
                center_m: r,
                half_m: hr,
            },
        ) = (HAND_BOXES[0].shape, HAND_BOXES[1].shape)
        else {
            panic!("boxes")
        };
        assert_eq!((l[0], l[1], l[2], hl), (r[0], -r[1], r[2], hr));
        assert!((l[0] - hl[0] - 0.0415).abs() < 1e-4 && (l[0] + hl[0] - 0.1733).abs() < 1e-4);
        for s in ["capsule", "box"] {
            assert_eq!(HandShape::parse(s).map(HandShape::name), Some(s));
        }
        assert_eq!(HandShape::parse("sphere"), None);
    }

    #[test]
    fn colliders_sit_on_known_bodies_and_mass_is_the_published_one() {
        for c in COLLIDERS {
            assert!(body(c.body).is_some(), "{}", c.name);
        }
        // 33.341 kg: Unitree's g1_29dof_rev_1_0 (mjlab g1.xml and the HAIC scene agree).
        assert!(
            (total_mass_kg() - 33.341).abs() < 0.01,
            "{}",
            total_mass_kg()
        );
        let r = joint_ranges_rad();
        assert_eq!(r[3], [-0.087267, 2.8798]); // knee
        for [lo, hi] in r {
            assert!(lo < hi);
        }
    }
}
