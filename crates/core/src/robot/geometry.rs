//! The robot's collision model as a task chooses it ([`RobotGeometry`]): the hands' shape
//! ([`HandShape`], `[sim] hand_shape`) and whether the ankles carry colliders
//! ([`ANKLE_COLLIDERS`], `[sim] ankle_colliders`), on top of
//! [`COLLIDERS`](super::model::COLLIDERS).

use super::model::{colliders, Collider, HandShape, Shape};

const fn ankle_sphere(name: &'static str, body: &'static str) -> Collider {
    Collider {
        name,
        body,
        shape: Shape::Sphere {
            center_m: [0.0, 0.0, 0.0],
            radius_m: 0.03,
        },
    }
}

/// A sphere at each ankle-pitch joint (radius 0.03 m, ours; `[sim] ankle_colliders`). Without it
/// our ankle has no collider between the shin capsule's lower end (0.290 m below the knee) and the
/// foot box's top face (0.328 m below it, joints at zero): a 3.8 cm gap that a skateboard's 2 cm
/// deck fits into, where the G1's ankle is solid (the authors' MuJoCo scenes collide the knee and
/// ankle-pitch links' meshes). The sphere spans 0.270–0.330 m below the knee, over the joint.
pub const ANKLE_COLLIDERS: [Collider; 2] = [
    ankle_sphere("left_ankle_collision", "left_ankle_pitch_link"),
    ankle_sphere("right_ankle_collision", "right_ankle_pitch_link"),
];

/// The robot's collision model as a task chooses it (`[sim] hand_shape`, `[sim] ankle_colliders`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RobotGeometry {
    /// The hands' shape.
    pub hands: HandShape,
    /// Whether the ankles carry [`ANKLE_COLLIDERS`].
    pub ankle_colliders: bool,
}

impl From<HandShape> for RobotGeometry {
    fn from(hands: HandShape) -> Self {
        Self {
            hands,
            ankle_colliders: false,
        }
    }
}

/// The robot's colliders for `g`: [`colliders`] of its hands, then [`ANKLE_COLLIDERS`] if chosen.
pub fn robot_colliders(g: RobotGeometry) -> Vec<Collider> {
    let mut out = colliders(g.hands).to_vec();
    if g.ankle_colliders {
        out.extend(ANKLE_COLLIDERS);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::model::{BODIES, COLLIDERS};

    #[test]
    fn ankle_colliders_are_two_spheres_that_close_the_ankle_gap_when_chosen() {
        // The ankles add two spheres after the 19, and only when chosen.
        assert_eq!(
            robot_colliders(HandShape::Capsule.into()),
            COLLIDERS.to_vec()
        );
        let ankles = robot_colliders(RobotGeometry {
            hands: HandShape::Capsule,
            ankle_colliders: true,
        });
        assert_eq!((ankles.len(), &ankles[19..]), (21, &ANKLE_COLLIDERS[..]));
        // Each sphere closes the gap: from 0.270 to 0.330 m below the knee (ankle pitch at 0.300),
        // past the shin capsule's end (0.290) and the foot box's top face (0.328).
        let pitch_below_knee = -BODIES
            .iter()
            .find(|b| b.name == "left_ankle_pitch_link")
            .unwrap()
            .pos_m[2];
        let roll_below_pitch = -BODIES
            .iter()
            .find(|b| b.name == "left_ankle_roll_link")
            .unwrap()
            .pos_m[2];
        let Shape::Sphere { center_m, radius_m } = ANKLE_COLLIDERS[0].shape else {
            panic!("a sphere")
        };
        let (top, bottom) = (
            pitch_below_knee - center_m[2] - radius_m,
            pitch_below_knee - center_m[2] + radius_m,
        );
        assert!((top - 0.27001).abs() < 1e-4 && (bottom - 0.33001).abs() < 1e-4);
        assert!(top < 0.290 && bottom > pitch_below_knee + roll_below_pitch + 0.010);
    }
}
