//! Our objects and terrain against the HAIC authors' reference scenes, and resting poses.

use haic_sim::mujoco_rs::prelude::*;
use haic_sim::placement::Placement;
use haic_sim::scene::{build_scene, default_placement, Asset};
use std::path::PathBuf;

fn reference(name: &str) -> Option<MjModel> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/reference/haic-scenes")
        .join(format!("g1_29dof_rev_1_0_{name}.xml"));
    if !p.exists() {
        eprintln!(
            "SKIP: {} absent (../shared not beside the repository)",
            p.display()
        );
        return None;
    }
    Some(MjModel::from_xml(&p).unwrap_or_else(|e| panic!("{}: {e:?}", p.display())))
}

fn geom_size(m: &MjModel, name: &str) -> [f64; 3] {
    let g = m
        .name_to_id(MjtObjBase::mjOBJ_GEOM, name)
        .unwrap_or_else(|| panic!("geom {name}"));
    m.geom_size()[g]
}

fn joint_axis(m: &MjModel, name: &str) -> [f64; 3] {
    let j = m
        .name_to_id(MjtObjBase::mjOBJ_JOINT, name)
        .unwrap_or_else(|| panic!("joint {name}"));
    m.jnt_axis()[j]
}

fn scene_with(asset: Asset) -> haic_sim::Scene {
    build_scene("test", &[(asset.body_name(), default_placement(asset))]).expect("scene compiles")
}

#[test]
fn box_matches_the_reference() {
    let ours = scene_with(Asset::Box);
    assert_eq!(geom_size(&ours.model, "mybox_geom"), [0.14, 0.18, 0.175]);
    let Some(r) = reference("box") else { return };
    assert_eq!(geom_size(&r, "box"), geom_size(&ours.model, "mybox_geom"));
}

/// `[sim] cart_handle_x_m` moves the posts and the bar together along the deck; the default is
/// the shipped 0.40 m; the deck and the mass stay.
#[test]
fn the_cart_handle_moves_along_the_deck() {
    use haic_sim::scene::{build_scene_from, AssetGeometry, ObjectBuild, CART_HANDLE_X_M};
    let at = default_placement(Asset::Cart);
    let build = |x: f64| {
        build_scene_from(
            "test",
            &[("cart", ObjectBuild::Shipped(Asset::Cart), at)],
            haic_core::robot::model::HandShape::Capsule,
            &AssetGeometry { cart_handle_x_m: x },
        )
        .expect("scene compiles")
        .0
    };
    let pos = |s: &haic_sim::Scene, g: &str| {
        let id = s.model.name_to_id(MjtObjBase::mjOBJ_GEOM, g).unwrap();
        s.model.geom_pos()[id]
    };
    let (shipped, moved) = (build(CART_HANDLE_X_M), build(0.31));
    for g in ["cart_handle", "cart_post_left", "cart_post_right"] {
        assert!((pos(&shipped, g)[0] - 0.40).abs() < 1e-9, "{g}");
        assert!((pos(&moved, g)[0] - 0.31).abs() < 1e-9, "{g}");
        assert_eq!(pos(&shipped, g)[1..], pos(&moved, g)[1..], "{g}");
    }
    assert_eq!(pos(&shipped, "cart_deck"), pos(&moved, "cart_deck"));
    assert_eq!(
        scene_with(Asset::Cart).model.body_mass(),
        moved.model.body_mass()
    );
    assert_eq!(AssetGeometry::default().cart_handle_x_m, CART_HANDLE_X_M);
}

#[test]
fn cart_matches_the_reference_layout() {
    let ours = scene_with(Asset::Cart);
    let m = &*ours.model;
    let bid = m.name_to_id(MjtObjBase::mjOBJ_BODY, "cart").unwrap();
    let subtree: f64 = (0..m.ffi().nbody as usize)
        .filter(|&b| m.body_rootid()[b] as usize == bid)
        .map(|b| m.body_mass()[b])
        .sum();
    assert!((subtree - 13.0).abs() < 1e-9, "cart mass {subtree}");
    let Some(r) = reference("push_cart") else {
        return;
    };
    assert_eq!(geom_size(&r, "board_deck_geom"), geom_size(m, "cart_deck"));
    for name in Asset::Cart.joint_names() {
        assert_eq!(
            joint_axis(&r, &name),
            joint_axis(m, &name),
            "axis of {name}"
        );
    }
    // Wheel radius.
    assert_eq!(
        geom_size(&r, "front_left_wheel_geom_1")[0],
        geom_size(m, "front_left_wheel_geom")[0]
    );
}

#[test]
fn skateboard_matches_the_reference_layout() {
    let ours = scene_with(Asset::Skateboard);
    let m = &*ours.model;
    let Some(r) = reference("skateboard") else {
        return;
    };
    for name in Asset::Skateboard.joint_names() {
        assert_eq!(
            joint_axis(&r, &name),
            joint_axis(m, &name),
            "axis of {name}"
        );
    }
    let (rd, od) = (geom_size(&r, "board_deck"), geom_size(m, "skateboard_deck"));
    assert_eq!(rd[0], od[0], "deck half length");
    assert!(
        (rd[1] - od[1]).abs() <= 0.005 + 1e-12,
        "deck half width {} vs {}",
        rd[1],
        od[1]
    );
    assert_eq!(rd[2], od[2], "deck half thickness");
}

#[test]
fn stairslope_matches_the_reference_terrain() {
    let ours = scene_with(Asset::StairSlope);
    let m = &*ours.model;
    let Some(r) = reference("box_stair") else {
        return;
    };
    // The reference names its steps base1 (lowest), step2, step3 (highest).
    for (rn, on) in [
        ("platform", "platform"),
        ("base1", "step1"),
        ("step2", "step2"),
        ("step3", "step3"),
    ] {
        let (a, b) = (geom_size(&r, rn), geom_size(m, on));
        assert!(
            (0..3).all(|k| (a[k] - b[k]).abs() < 1e-9),
            "{on}: {b:?} vs reference {rn} {a:?}"
        );
    }
    let (rs, os) = (geom_size(&r, "slope_plane"), geom_size(m, "slope_plane"));
    assert!(
        (rs[0] - os[0]).abs() < 0.011,
        "slope half length {} vs {}",
        rs[0],
        os[0]
    );
    // Geom offsets relative to the platform centre agree (the reference frame sits on the ground).
    let gpos =
        |mm: &MjModel, n: &str| mm.geom_pos()[mm.name_to_id(MjtObjBase::mjOBJ_GEOM, n).unwrap()];
    for (rn, on) in [("base1", "step1"), ("step2", "step2"), ("step3", "step3")] {
        let (a, b) = (gpos(&r, rn), gpos(m, on));
        let pr = gpos(&r, "platform");
        for k in 0..3 {
            assert!(
                (a[k] - pr[k] - b[k]).abs() < 1e-9,
                "{on} offset {k}: {} vs {}",
                a[k] - pr[k],
                b[k]
            );
        }
    }
}

#[test]
fn objects_rest_on_the_ground_at_their_clip_heights() {
    for asset in [
        Asset::Box,
        Asset::Cart,
        Asset::Skateboard,
        Asset::StairSlope,
    ] {
        let at = default_placement(asset);
        let scene = build_scene(
            "rest",
            &[(
                asset.body_name(),
                Placement {
                    pos_m: [3.0, 0.0, at.pos_m[2]],
                    quat: at.quat,
                },
            )],
        )
        .unwrap();
        let m = &*scene.model;
        let mut d = MjData::new(scene.model.clone());
        d.forward();
        // Lowest point of the asset's collision geoms, from MuJoCo's bounding boxes.
        let mut lowest = f64::INFINITY;
        for g in 0..m.ffi().ngeom as usize {
            let b = m.geom_bodyid()[g] as usize;
            let name = m.id_to_name(MjtObjBase::mjOBJ_GEOM, g).unwrap_or("");
            // The slope plate's lower edge dips its thickness below ground; its top surface is checked below.
            if scene.robot.robot_geoms.contains(&g)
                || b == 0
                || m.geom_contype()[g] == 0
                || name == "slope_plane"
            {
                continue;
            }
            let aabb = m.geom_aabb()[g];
            let c = d.geom_xpos()[g];
            let mat = d.geom_xmat()[g];
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let l = [
                            aabb[0] + sx * aabb[3],
                            aabb[1] + sy * aabb[4],
                            aabb[2] + sz * aabb[5],
                        ];
                        lowest = lowest.min(c[2] + mat[6] * l[0] + mat[7] * l[1] + mat[8] * l[2]);
                    }
                }
            }
        }
        assert!(lowest.abs() < 1e-6, "{asset:?}: lowest point at {lowest} m");
        if asset == Asset::StairSlope {
            // The slope's top surface meets the ground at its far end and the platform top at its near end.
            let g = m.name_to_id(MjtObjBase::mjOBJ_GEOM, "slope_plane").unwrap();
            let (c, mat, h) = (d.geom_xpos()[g], d.geom_xmat()[g], m.geom_size()[g]);
            let z_at = |sx: f64| c[2] + mat[6] * sx * h[0] + mat[8] * h[2];
            assert!(z_at(1.0).abs() < 1e-9, "slope end at {} m", z_at(1.0));
            assert!(
                (z_at(-1.0) - 0.30).abs() < 1e-9,
                "slope top at {} m",
                z_at(-1.0)
            );
        }
    }
}
