//! Small f64 3-D math on plain arrays: vectors `[x, y, z]` and unit quaternions `[w, x, y, z]`
//! (w first, as in MuJoCo, Isaac Lab and the clips' `body_quat_w`).
//!
//! Conventions: a quaternion `q` is the rotation of a frame relative to the world, so
//! [`quat_rotate`]`(q, v)` maps a vector from that frame into world coordinates and
//! [`quat_rotate_inv`] maps world into the frame. `quat_mul(a, b)` applies `b` first, then `a`.
//! Rotation matrices are row-major `[[f64; 3]; 3]` with `world = R · local`. Angles are radians.
//! The world's up axis is +z, so gravity points along −z.

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A quaternion `[w, x, y, z]`.
pub type Quat = [f64; 4];
/// A row-major 3×3 matrix.
pub type Mat3 = [[f64; 3]; 3];

/// The identity rotation.
pub const QUAT_IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];
/// Direction of gravity in the world frame (unit, pointing down).
pub const GRAVITY_DIR_W: Vec3 = [0.0, 0.0, -1.0];

// ---------------------------------------------------------------------------------------------
// Vectors.

pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean length.
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// Euclidean distance ‖a − b‖.
pub fn distance(a: Vec3, b: Vec3) -> f64 {
    norm(sub(a, b))
}

/// `a / ‖a‖`; the zero vector stays zero.
pub fn normalize(a: Vec3) -> Vec3 {
    let n = norm(a);
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        a
    }
}

// ---------------------------------------------------------------------------------------------
// Quaternions.

/// Hamilton product `a ⊗ b` (the rotation `b` followed by `a`).
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    let [aw, ax, ay, az] = a;
    let [bw, bx, by, bz] = b;
    [
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ]
}

/// Conjugate `[w, −x, −y, −z]`: the inverse of a unit quaternion.
pub fn quat_conj(q: Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Four-dimensional dot product `⟨a, b⟩`.
pub fn quat_dot(a: Quat, b: Quat) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Length ‖q‖.
pub fn quat_norm(q: Quat) -> f64 {
    quat_dot(q, q).sqrt()
}

/// `q / ‖q‖`; a zero (or non-finite-length) quaternion gives the identity.
pub fn quat_normalize(q: Quat) -> Quat {
    let n = quat_norm(q);
    if n > 0.0 && n.is_finite() {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        QUAT_IDENTITY
    }
}

/// `q` or `−q`, whichever has `w ≥ 0` (the same rotation, angle ≤ π).
pub fn quat_canonical(q: Quat) -> Quat {
    if q[0] < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        q
    }
}

/// Rotates `v` by the unit quaternion `q` (frame → world).
pub fn quat_rotate(q: Quat, v: Vec3) -> Vec3 {
    // v' = v + 2w (u × v) + 2 u × (u × v), u = vector part.
    let u = [q[1], q[2], q[3]];
    let t = scale(cross(u, v), 2.0);
    add(add(v, scale(t, q[0])), cross(u, t))
}

/// Rotates `v` by the inverse of the unit quaternion `q` (world → frame).
pub fn quat_rotate_inv(q: Quat, v: Vec3) -> Vec3 {
    quat_rotate(quat_conj(q), v)
}

/// The rotation by `angle` about `axis` (normalised here; a zero axis gives the identity).
pub fn quat_from_axis_angle(axis: Vec3, angle: f64) -> Quat {
    let n = norm(axis);
    if n == 0.0 {
        return QUAT_IDENTITY;
    }
    let (s, c) = (0.5 * angle).sin_cos();
    let k = s / n;
    [c, axis[0] * k, axis[1] * k, axis[2] * k]
}

/// Axis and angle of a unit quaternion, angle in `[0, π]` (the shorter way round). The identity
/// gives axis `[1, 0, 0]` and angle 0.
pub fn quat_to_axis_angle(q: Quat) -> (Vec3, f64) {
    let q = quat_canonical(q);
    let v = [q[1], q[2], q[3]];
    let s = norm(v);
    if s < 1e-15 {
        return ([1.0, 0.0, 0.0], 0.0);
    }
    (scale(v, 1.0 / s), 2.0 * s.atan2(q[0]))
}

/// Log map: the rotation vector `axis · angle` of a unit quaternion, angle in `[0, π]`.
pub fn quat_log(q: Quat) -> Vec3 {
    let (axis, angle) = quat_to_axis_angle(q);
    scale(axis, angle)
}

/// Exp map: the quaternion of a rotation vector `axis · angle`.
pub fn quat_from_rotvec(r: Vec3) -> Quat {
    quat_from_axis_angle(r, norm(r))
}

/// The rotation taking frame `a` to frame `b`, expressed in `a`'s frame: `a* ⊗ b`.
pub fn quat_relative(a: Quat, b: Quat) -> Quat {
    quat_mul(quat_conj(a), b)
}

/// Rotation vector (axis · angle, in `a`'s frame) of the relative rotation from `a` to `b`;
/// its length is [`quat_angle_distance`]`(a, b)`.
pub fn quat_rotvec_between(a: Quat, b: Quat) -> Vec3 {
    quat_log(quat_relative(a, b))
}

/// Angle between two orientations, `2 · acos(|⟨q₁, q₂⟩|)` with the dot clamped to `[0, 1]`,
/// in `[0, π]`; `q` and `−q` are at distance 0. This is the paper's orientation error.
pub fn quat_angle_distance(q1: Quat, q2: Quat) -> f64 {
    2.0 * quat_dot(q1, q2).abs().min(1.0).acos()
}

/// Rotation matrix (`world = R · local`) of a unit quaternion.
pub fn quat_to_matrix(q: Quat) -> Mat3 {
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// Unit quaternion (with `w ≥ 0`) of a rotation matrix (Shepperd's method, stable for every angle).
pub fn quat_from_matrix(m: Mat3) -> Quat {
    let trace = m[0][0] + m[1][1] + m[2][2];
    let q = if trace > 0.0 {
        let s = 2.0 * (1.0 + trace).sqrt(); // s = 4w
        [
            0.25 * s,
            (m[2][1] - m[1][2]) / s,
            (m[0][2] - m[2][0]) / s,
            (m[1][0] - m[0][1]) / s,
        ]
    } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
        let s = 2.0 * (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt(); // s = 4x
        [
            (m[2][1] - m[1][2]) / s,
            0.25 * s,
            (m[0][1] + m[1][0]) / s,
            (m[0][2] + m[2][0]) / s,
        ]
    } else if m[1][1] > m[2][2] {
        let s = 2.0 * (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt(); // s = 4y
        [
            (m[0][2] - m[2][0]) / s,
            (m[0][1] + m[1][0]) / s,
            0.25 * s,
            (m[1][2] + m[2][1]) / s,
        ]
    } else {
        let s = 2.0 * (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt(); // s = 4z
        [
            (m[1][0] - m[0][1]) / s,
            (m[0][2] + m[2][0]) / s,
            (m[1][2] + m[2][1]) / s,
            0.25 * s,
        ]
    };
    quat_canonical(quat_normalize(q))
}

/// Heading (yaw about world z) of an orientation, in `(−π, π]`: the angle of the frame's x axis
/// projected onto the ground plane.
pub fn yaw(q: Quat) -> f64 {
    let [w, x, y, z] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// The yaw-only part of an orientation: rotation about world z by [`yaw`]`(q)`.
pub fn quat_yaw_only(q: Quat) -> Quat {
    quat_from_axis_angle([0.0, 0.0, 1.0], yaw(q))
}

/// Gravity direction (unit, world `[0, 0, −1]`) expressed in the frame of orientation `q`:
/// `[0, 0, −1]` when upright.
pub fn projected_gravity(q: Quat) -> Vec3 {
    quat_rotate_inv(q, GRAVITY_DIR_W)
}

/// A world point expressed in the frame at `frame_pos` with orientation `frame_quat`:
/// `R(q)ᵀ · (p − frame_pos)`.
pub fn world_to_frame(frame_pos: Vec3, frame_quat: Quat, point_w: Vec3) -> Vec3 {
    quat_rotate_inv(frame_quat, sub(point_w, frame_pos))
}

/// A point given in the frame (`frame_pos`, `frame_quat`) expressed in the world: `R(q) · p + frame_pos`.
pub fn frame_to_world(frame_pos: Vec3, frame_quat: Quat, point_f: Vec3) -> Vec3 {
    add(quat_rotate(frame_quat, point_f), frame_pos)
}

/// Solves the 4×4 system `a x = b` (Gaussian elimination with partial pivoting; a zero pivot
/// leaves its unknown at 0): the damped least-squares steps over an arm's four joints
/// (`haic_env::depenetrate`, `haic_sim::clip_fit`).
pub fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> [f64; 4] {
    for col in 0..4 {
        let p = (col..4)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, p);
        b.swap(col, p);
        let d = a[col][col];
        if d.abs() < 1e-12 {
            continue;
        }
        for row in col + 1..4 {
            let f = a[row][col] / d;
            let pivot_row = a[col];
            for (v, p) in a[row].iter_mut().zip(pivot_row).skip(col) {
                *v -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for row in (0..4).rev() {
        let s: f64 = (row + 1..4).map(|k| a[row][k] * x[k]).sum();
        x[row] = if a[row][row].abs() < 1e-12 {
            0.0
        } else {
            (b[row] - s) / a[row][row]
        };
    }
    x
}

#[cfg(test)]
mod solve4_tests {
    use super::solve4;

    /// A hand-worked 4×4 system: x = [1, −2, 0.5, 3].
    #[test]
    fn solve4_hand_worked() {
        let a = [
            [4.0, 1.0, 0.0, 0.0],
            [1.0, 3.0, 1.0, 0.0],
            [0.0, 1.0, 2.0, 0.5],
            [0.0, 0.0, 0.5, 1.0],
        ];
        let x = [1.0, -2.0, 0.5, 3.0];
        let b = [0, 1, 2, 3].map(|r| (0..4).map(|k| a[r][k] * x[k]).sum::<f64>());
        // b = [4 − 2, 1 − 6 + 0.5, −2 + 1 + 1.5, 0.25 + 3] = [2, −4.5, 0.5, 3.25]
        assert_eq!(b, [2.0, -4.5, 0.5, 3.25]);
        let got = solve4(a, b);
        for k in 0..4 {
            assert!((got[k] - x[k]).abs() < 1e-12, "{got:?}");
        }
    }
}
