//! `check_clip` on the authors' clips, and on clips broken on purpose.

use haic_core::motion::MotionClip;
use haic_sim::clip::{check_clip, CheckConfig, ClipScene};
use std::path::PathBuf;

fn shared(rel: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared")
        .join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "SKIP: {} absent (../shared not beside the repository)",
            p.display()
        );
        None
    }
}

#[test]
fn every_shared_clip_passes_the_kinematic_check() {
    let Some(root) = shared("data") else { return };
    let mut n = 0;
    for set in ["haic-motions", "hdmi-motions"] {
        for e in std::fs::read_dir(root.join(set)).unwrap() {
            let dir = e.unwrap().path();
            let clip = MotionClip::load(&dir).unwrap();
            let cs = ClipScene::new("check", &clip).unwrap();
            let c = check_clip(&cs, &clip, &CheckConfig::default());
            assert!(c.failures.is_empty(), "{}: {:?}", dir.display(), c.failures);
            assert_eq!(c.frames, clip.num_frames());
            // The clips' robot bodies agree with our forward kinematics to a few centimetres.
            assert!(
                c.fk_position_error.mean < 0.04,
                "{}: FK error {:?}",
                dir.display(),
                c.fk_position_error
            );
            n += 1;
        }
    }
    assert_eq!(n, 11);
}

#[test]
fn a_sunken_robot_and_a_misplaced_object_fail() {
    let Some(dir) = shared("data/haic-motions/box_1") else {
        return;
    };
    let clip = MotionClip::load(&dir).unwrap();
    let cfg = CheckConfig::default();

    // The whole robot 0.2 m lower: its feet go through the floor.
    let mut parts = clip.parts().clone();
    let b = parts.body_names.len();
    for t in 0..parts.num_frames {
        for k in 0..28 {
            parts.body_pos_w[t * b + k][2] -= 0.2;
        }
    }
    let sunk = MotionClip::from_parts(parts).unwrap();
    let cs = ClipScene::new("sunk", &sunk).unwrap();
    let c = check_clip(&cs, &sunk, &cfg);
    assert!(
        c.ground_penetration.max > 0.15,
        "{:?}",
        c.ground_penetration
    );
    assert!(
        c.failures.iter().any(|f| f.contains("penetration")),
        "{:?}",
        c.failures
    );

    // The box 0.5 m to the side of where the hands are: contact labels no longer fit.
    let mut parts = clip.parts().clone();
    for t in 0..parts.num_frames {
        parts.body_pos_w[t * b + 28][1] += 0.5;
    }
    let moved = MotionClip::from_parts(parts).unwrap();
    let cs = ClipScene::new("moved", &moved).unwrap();
    let c = check_clip(&cs, &moved, &cfg);
    assert!(
        c.object_contact_hand_distance_m.unwrap() > 0.2,
        "{:?}",
        c.object_contact_hand_distance_m
    );
    assert!(!c.failures.is_empty());
}

#[test]
fn a_clip_with_an_unknown_object_is_refused() {
    let Some(dir) = shared("data/haic-motions/box_1") else {
        return;
    };
    let clip = MotionClip::load(&dir).unwrap();
    let mut parts = clip.parts().clone();
    parts.body_names[28] = "teapot".into();
    let odd = MotionClip::from_parts(parts).unwrap();
    let err = ClipScene::new("odd", &odd)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("teapot"), "{err}");
}

#[test]
fn the_generated_default_clip_checks_clean() {
    let clip = haic_sim::default_clip::generate().unwrap();
    assert_eq!(clip.num_frames(), 300);
    let cs = ClipScene::new("default", &clip).unwrap();
    let c = check_clip(&cs, &clip, &CheckConfig::default());
    eprintln!("{c:?}");
    assert!(c.failures.is_empty(), "{:?}", c.failures);
    // Built by our own forward kinematics: bodies agree with FK to rounding.
    assert!(c.fk_position_error.max < 1e-9, "{:?}", c.fk_position_error);
    assert!(
        c.ground_penetration.max < 1e-3,
        "{:?}",
        c.ground_penetration
    );
    assert!(
        c.object_penetration.max < 0.02,
        "{:?}",
        c.object_penetration
    );
    assert_eq!(c.foot_contact_agreement, Some(1.0));
    assert!(c.object_contact_hand_distance_m.unwrap() < 0.01);
    // The box ends up lifted off the platform, carried.
    let last = clip.body_pos_w(clip.num_frames() - 1)[28];
    assert!(last[2] > 0.6, "box at {last:?}");
}

#[test]
fn a_saved_default_clip_loads_back_equal_up_to_f32() {
    let clip = haic_sim::default_clip::generate().unwrap();
    let dir = std::env::temp_dir().join(format!("haic_default_clip_{}", std::process::id()));
    clip.save(&dir).unwrap();
    let back = MotionClip::load(&dir).unwrap();
    assert_eq!(back.num_frames(), clip.num_frames());
    let (a, b) = (clip.body_pos_w(200)[28], back.body_pos_w(200)[28]);
    assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-6), "{a:?} vs {b:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_default_grasp_touches_the_box_with_the_hands_only_just_above_its_centre() {
    use haic_sim::mujoco_rs::prelude::*;
    let clip = haic_sim::default_clip::generate().unwrap();
    let cs = ClipScene::new("default", &clip).unwrap();
    let m = &*cs.scene.model;
    let mut d = MjData::new(Box::new(m.clone()));
    let the_box = cs
        .objects
        .iter()
        .find(|o| o.asset == haic_sim::scene::Asset::Box)
        .unwrap();
    let box_geoms = &the_box.geoms;
    let hands = cs.scene.robot.hand_geoms;
    for t in [haic_sim::default_clip::GRASP_FRAME, 200, 299] {
        cs.pose(&mut d, &clip, t);
        let mut hand_depth = [None; 2];
        let mut touch = vec![];
        for c in d.contact().iter().take(d.ffi().ncon as usize) {
            let (g1, g2) = (c.geom[0] as usize, c.geom[1] as usize);
            let other = if box_geoms.contains(&g1) {
                g2
            } else if box_geoms.contains(&g2) {
                g1
            } else {
                continue;
            };
            if !cs.scene.robot.robot_geoms.contains(&other) {
                continue;
            }
            let name = m
                .id_to_name(MjtObjBase::mjOBJ_GEOM, other)
                .unwrap_or("?")
                .to_string();
            match hands.iter().position(|&h| h == other) {
                Some(k) => {
                    hand_depth[k] = Some(-c.dist);
                    touch.push(c.pos);
                }
                // The forearms sat 14 mm and the wrists 9 mm inside the box before.
                None => assert!(
                    c.dist > -5e-4,
                    "frame {t}: {name} is {} m inside the box",
                    -c.dist
                ),
            }
        }
        for (k, depth) in hand_depth.iter().enumerate() {
            let depth =
                depth.unwrap_or_else(|| panic!("frame {t}: hand {k} does not touch the box"));
            let want = haic_sim::default_clip::GRASP_DEPTH_M;
            assert!(
                (depth - want).abs() < 1e-3,
                "frame {t}: hand {k} {depth} m deep, want {want}"
            );
        }
        // The box's centre is `GRIP_ABOVE_CENTRE_M` below the line between the hands' contacts
        // (the pinched box hangs from it and levels itself; through the centre its pitch was
        // neutral): within 1 cm, and not forward or back of it by more than 1 cm.
        let n = touch.len() as f64;
        let mid: Vec<f64> = (0..3)
            .map(|k| touch.iter().map(|p| p[k]).sum::<f64>() / n)
            .collect();
        let centre = d.xpos()[the_box.body];
        let above = mid[2] - centre[2];
        let want = haic_sim::default_clip::GRIP_ABOVE_CENTRE_M;
        assert!(
            (above - want).abs() < 0.01 && (mid[0] - centre[0]).abs() < 0.01,
            "frame {t}: contacts' midpoint {mid:?}, box centre {centre:?}"
        );
        // Level: point contacts cannot turn the box about the line between them (it used to turn
        // 1.1 rad with the torso).
        let q = clip.body_quat_w(t)[28];
        assert!(
            (q[0].abs() - 1.0).abs() < 1e-9,
            "frame {t}: box orientation {q:?}"
        );
    }
}

/// `wrist_contacts` measures a hand's distance to the object as the nearer of its hand and wrist
/// colliders': never farther than the hands alone, and on push_cart, whose reference wrists rest
/// on the handle bar, nearer by at least a centimetre on average while contact is labelled.
#[test]
fn wrist_contacts_count_the_wrists_as_the_hands() {
    let Some(dir) = shared("data/haic-motions/push_cart") else {
        return;
    };
    let clip = MotionClip::load(&dir).unwrap();
    let cs = ClipScene::new("check", &clip).unwrap();
    let hands = check_clip(&cs, &clip, &CheckConfig::default());
    let wrists = check_clip(
        &cs,
        &clip,
        &CheckConfig {
            wrist_contacts: true,
            ..CheckConfig::default()
        },
    );
    let (h, w) = (
        hands.object_contact_hand_distance_m.unwrap(),
        wrists.object_contact_hand_distance_m.unwrap(),
    );
    eprintln!("push_cart labelled hand distance: hands {h:.4} m, hands or wrists {w:.4} m");
    assert!(w + 0.01 <= h, "hands {h} m, with wrists {w} m");
    // Everything else is the same check.
    assert_eq!(hands.penetration, wrists.penetration);
    assert_eq!(hands.fk_position_error, wrists.fk_position_error);
}
