//! Hand-worked checks of the vector and quaternion helpers.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use haic_core::math::*;

const EPS: f64 = 1e-12;

fn close3(a: Vec3, b: Vec3) {
    assert!(distance(a, b) < EPS, "{a:?} vs {b:?}");
}

fn close4(a: Quat, b: Quat) {
    assert!(
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < EPS),
        "{a:?} vs {b:?}"
    );
}

fn rz90() -> Quat {
    // cos 45°, 0, 0, sin 45°
    [FRAC_PI_4.cos(), 0.0, 0.0, FRAC_PI_4.sin()]
}

#[test]
fn ninety_degrees_about_z_rotates_x_to_y() {
    let q = quat_from_axis_angle([0.0, 0.0, 1.0], FRAC_PI_2);
    close4(q, rz90());
    close3(quat_rotate(q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]);
    close3(quat_rotate(q, [0.0, 1.0, 0.0]), [-1.0, 0.0, 0.0]);
    close3(quat_rotate_inv(q, [0.0, 1.0, 0.0]), [1.0, 0.0, 0.0]);
    // The axis length does not matter.
    close4(quat_from_axis_angle([0.0, 0.0, 5.0], FRAC_PI_2), q);
}

#[test]
fn multiply_composes_right_first() {
    // 90° about z then 90° about x: x → y → z.
    let qz = quat_from_axis_angle([0.0, 0.0, 1.0], FRAC_PI_2);
    let qx = quat_from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2);
    let q = quat_mul(qx, qz);
    close3(quat_rotate(q, [1.0, 0.0, 0.0]), [0.0, 0.0, 1.0]);
    // Two 90° turns about z make 180°: [0, 0, 0, 1].
    close4(quat_mul(qz, qz), [0.0, 0.0, 0.0, 1.0]);
    // q ⊗ q* = identity.
    close4(quat_mul(q, quat_conj(q)), QUAT_IDENTITY);
}

#[test]
fn normalize_and_conjugate() {
    close4(quat_normalize([2.0, 0.0, 0.0, 0.0]), QUAT_IDENTITY);
    close4(quat_normalize([1.0, 1.0, 1.0, 1.0]), [0.5, 0.5, 0.5, 0.5]);
    close4(quat_normalize([0.0; 4]), QUAT_IDENTITY);
    close4(quat_conj([0.5, 0.5, -0.5, 0.5]), [0.5, -0.5, 0.5, -0.5]);
    assert!((quat_norm([0.5, 0.5, 0.5, 0.5]) - 1.0).abs() < EPS);
}

#[test]
fn angle_distance() {
    let rx90 = quat_from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2);
    assert!((quat_angle_distance(QUAT_IDENTITY, rx90) - FRAC_PI_2).abs() < 1e-9);
    // q and −q are the same rotation.
    let neg = rx90.map(|v| -v);
    assert!(quat_angle_distance(rx90, neg).abs() < 1e-6);
    // 180° about z vs identity.
    assert!((quat_angle_distance(QUAT_IDENTITY, [0.0, 0.0, 0.0, 1.0]) - PI).abs() < 1e-9);
    // A dot slightly above 1 from rounding is clamped, not NaN.
    assert_eq!(
        quat_angle_distance([1.0 + 1e-12, 0.0, 0.0, 0.0], QUAT_IDENTITY),
        0.0
    );
}

#[test]
fn axis_angle_and_log_of_relative_rotation() {
    let a = quat_from_axis_angle([0.0, 0.0, 1.0], 0.3);
    let b = quat_from_axis_angle([0.0, 0.0, 1.0], 1.0);
    // From a to b is +0.7 rad about z.
    close3(quat_rotvec_between(a, b), [0.0, 0.0, 0.7]);
    close3(quat_rotvec_between(b, a), [0.0, 0.0, -0.7]);
    let (axis, angle) = quat_to_axis_angle(quat_from_axis_angle([0.0, 1.0, 0.0], 2.0));
    close3(axis, [0.0, 1.0, 0.0]);
    assert!((angle - 2.0).abs() < EPS);
    // −q gives the same (shorter) rotation vector.
    let q = quat_from_axis_angle([1.0, 0.0, 0.0], 0.4);
    close3(quat_log(q.map(|v| -v)), [0.4, 0.0, 0.0]);
    close4(quat_from_rotvec([0.0, 0.0, FRAC_PI_2]), rz90());
    close3(quat_log(QUAT_IDENTITY), [0.0; 3]);
}

#[test]
fn rotation_matrix_both_ways() {
    // Rz(90°) = [[0, −1, 0], [1, 0, 0], [0, 0, 1]].
    let m = quat_to_matrix(rz90());
    let want = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    for (r, w) in m.iter().zip(want) {
        close3(*r, w);
    }
    close4(quat_from_matrix(want), rz90());
    // 180° rotations (trace −1) take the non-trace branches.
    for axis in [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
    ] {
        let q = quat_from_axis_angle(axis, PI);
        let back = quat_from_matrix(quat_to_matrix(q));
        assert!(
            quat_angle_distance(q, back) < 1e-6,
            "{axis:?}: {q:?} vs {back:?}"
        );
    }
    let q = quat_normalize([0.3, -0.2, 0.9, 0.1]);
    assert!(quat_angle_distance(q, quat_from_matrix(quat_to_matrix(q))) < 1e-7);
}

#[test]
fn yaw_only_heading() {
    // Yaw 60° then pitch 30° (pitch about the body's y axis): heading stays 60°.
    let yaw_q = quat_from_axis_angle([0.0, 0.0, 1.0], PI / 3.0);
    let q = quat_mul(yaw_q, quat_from_axis_angle([0.0, 1.0, 0.0], PI / 6.0));
    assert!((yaw(q) - PI / 3.0).abs() < EPS);
    close4(quat_yaw_only(q), yaw_q);
    assert!(yaw(QUAT_IDENTITY).abs() < EPS);
}

#[test]
fn projected_gravity_in_body_frame() {
    close3(projected_gravity(QUAT_IDENTITY), [0.0, 0.0, -1.0]);
    // Pitched forward 90° about y: body x points down, so gravity is +x in the body frame.
    let q = quat_from_axis_angle([0.0, 1.0, 0.0], FRAC_PI_2);
    close3(projected_gravity(q), [1.0, 0.0, 0.0]);
    // Yaw does not change it.
    close3(projected_gravity(rz90()), [0.0, 0.0, -1.0]);
}

#[test]
fn world_point_into_frame_and_back() {
    // Frame at (1, 2, 0) turned 90° about z; the world point (1, 3, 0) is 1 m ahead along the frame's x.
    let (pos, q) = ([1.0, 2.0, 0.0], rz90());
    close3(world_to_frame(pos, q, [1.0, 3.0, 0.0]), [1.0, 0.0, 0.0]);
    close3(frame_to_world(pos, q, [1.0, 0.0, 0.5]), [1.0, 3.0, 0.5]);
}

#[test]
fn vector_basics() {
    close3(cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
    assert_eq!(dot([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]), 32.0);
    assert_eq!(norm([3.0, 4.0, 0.0]), 5.0);
    close3(normalize([0.0, 0.0, 2.0]), [0.0, 0.0, 1.0]);
    close3(
        add(
            sub([1.0, 1.0, 1.0], [0.5, 0.0, 2.0]),
            scale([1.0, 0.0, 0.0], 2.0),
        ),
        [2.5, 1.0, -1.0],
    );
}
