//! Motion clips: the real HAIC/HDMI clips load and round-trip; malformed clips are rejected with
//! messages that name the file, the key and the expectation.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use haic_core::math::{quat_from_axis_angle, quat_norm};
use haic_core::motion::{FloatDtype, MotionClip, MotionParts, ObjectPoints, META_JSON, MOTION_NPZ};
use haic_core::npy::{self, NpyArray, NpyData, NpzCompression};
use haic_core::robot::{JOINT_NAMES, NUM_JOINTS, NUM_TRACKED_BODIES, TRACKED_BODY_NAMES};

fn shared_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

/// Every clip folder under `shared/data/{haic,hdmi}-motions`, or `None` (and a SKIP line) when absent.
fn real_clips() -> Option<Vec<PathBuf>> {
    let shared = shared_dir();
    if !shared.is_dir() {
        println!("SKIP: ../shared absent");
        return None;
    }
    let mut dirs = Vec::new();
    for set in ["haic-motions", "hdmi-motions"] {
        let root = shared.join("data").join(set);
        let Ok(entries) = std::fs::read_dir(&root) else {
            println!("SKIP: {} absent", root.display());
            continue;
        };
        for e in entries.flatten() {
            if e.path().join(MOTION_NPZ).is_file() {
                dirs.push(e.path());
            }
        }
    }
    dirs.sort();
    Some(dirs)
}

/// A fresh empty folder under the system temp dir.
fn temp_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!("haic-core-{tag}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small valid clip: T = 5 frames, the 28 robot bodies + `box`, the 29 joints + `lid_joint`.
fn synthetic_parts() -> MotionParts {
    let t = 5;
    let mut body_names: Vec<String> = TRACKED_BODY_NAMES.iter().map(|s| s.to_string()).collect();
    body_names.push("box".into());
    let mut joint_names: Vec<String> = JOINT_NAMES.iter().map(|s| s.to_string()).collect();
    joint_names.push("lid_joint".into());
    let (b, j) = (body_names.len(), joint_names.len());
    let mut p = MotionParts {
        fps: 50.0,
        body_names,
        joint_names,
        num_frames: t,
        body_pos_w: Vec::new(),
        body_quat_w: Vec::new(),
        body_lin_vel_w: Vec::new(),
        body_ang_vel_w: Vec::new(),
        joint_pos: Vec::new(),
        joint_vel: Vec::new(),
        object_contact_cols: 1,
        object_contact: Vec::new(),
        body_contact: Some(vec![0.0; t * 8]),
        feet_contact: Some(vec![1.0; t * 2]),
        object_points: Some(ObjectPoints {
            num_objects: 1,
            points_per_object: 4,
            points: vec![[0.1, 0.2, 0.3]; 4],
        }),
        extra_meta: Default::default(),
        extra_arrays: BTreeMap::new(),
        dtype: FloatDtype::F64,
    };
    for f in 0..t {
        for k in 0..b {
            let x = 0.01 * f as f64 + 0.1 * k as f64;
            p.body_pos_w.push([x, -x, 0.7]);
            p.body_quat_w
                .push(quat_from_axis_angle([0.0, 0.0, 1.0], 0.05 * (f + k) as f64));
            p.body_lin_vel_w.push([0.5, 0.0, 0.0]);
            p.body_ang_vel_w.push([0.0, 0.0, 0.1]);
        }
        for i in 0..j {
            p.joint_pos.push(0.001 * (f * j + i) as f64);
            p.joint_vel.push(0.05);
        }
        p.object_contact.push(if f >= 2 { 1.0 } else { 0.0 });
    }
    p
}

/// Saves the synthetic clip, lets `edit` change its npz arrays / meta JSON, and returns the folder.
fn broken_clip(
    tag: &str,
    edit: impl FnOnce(&mut BTreeMap<String, NpyArray>, &mut serde_json::Value),
) -> PathBuf {
    let dir = temp_dir(tag);
    MotionClip::from_parts(synthetic_parts())
        .unwrap()
        .save(&dir)
        .unwrap();
    let mut arrays = npy::read_npz(&dir.join(MOTION_NPZ)).unwrap();
    let mut meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(META_JSON)).unwrap()).unwrap();
    edit(&mut arrays, &mut meta);
    let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(k, a)| (k.as_str(), a)).collect();
    npy::write_npz(&dir.join(MOTION_NPZ), &refs, NpzCompression::Stored).unwrap();
    haic_core::fs::write_atomic(
        &dir.join(META_JSON),
        serde_json::to_string(&meta).unwrap().as_bytes(),
    )
    .unwrap();
    dir
}

/// Loads a clip that must fail and returns the message.
fn load_err(dir: &Path) -> String {
    let msg = MotionClip::load(dir)
        .expect_err("clip should be rejected")
        .to_string();
    std::fs::remove_dir_all(dir).ok();
    msg
}

fn f64_data(a: &mut NpyArray) -> &mut Vec<f64> {
    match &mut a.data {
        NpyData::F64(v) => v,
        other => panic!("expected f64 data, found {other:?}"),
    }
}

#[test]
fn every_real_clip_loads() {
    let Some(dirs) = real_clips() else { return };
    assert!(
        !dirs.is_empty(),
        "no clips found under {}",
        shared_dir().display()
    );
    for dir in &dirs {
        let clip = MotionClip::load(dir).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(clip.fps(), 50.0);
        assert!(clip.num_frames() > 100);
        assert_eq!(
            &clip.body_names()[..NUM_TRACKED_BODIES],
            TRACKED_BODY_NAMES.map(String::from).as_slice()
        );
        assert_eq!(
            &clip.joint_names()[..NUM_JOINTS],
            JOINT_NAMES.map(String::from).as_slice()
        );
        assert!(
            !clip.object_body_names().is_empty(),
            "{}: no object body",
            dir.display()
        );
        assert_eq!(clip.body_index("pelvis"), Some(0));
        let last = clip.num_frames() - 1;
        assert!(clip
            .body_quat_w(last)
            .iter()
            .all(|q| (quat_norm(*q) - 1.0).abs() < 1e-3));
        if let Some(op) = clip.object_points() {
            assert_eq!(op.num_objects, clip.object_body_names().len());
        }
        println!(
            "{}: T = {}, B = {}, J = {}, objects {:?}, object joints {:?}, contact cols {}, dtype {:?}, body_contact {}, object_points {:?}",
            dir.file_name().unwrap().to_string_lossy(),
            clip.num_frames(),
            clip.num_bodies(),
            clip.num_joints(),
            clip.object_body_names(),
            clip.object_joint_names(),
            clip.object_contact_cols(),
            clip.dtype(),
            clip.body_contact(0).is_some(),
            clip.object_points().map(|p| (p.num_objects, p.points_per_object)),
        );
    }
}

#[test]
fn real_clips_round_trip() {
    let Some(dirs) = real_clips() else { return };
    for dir in &dirs {
        let clip = MotionClip::load(dir).unwrap();
        let out = temp_dir("roundtrip");
        clip.save(&out).unwrap();
        let back = MotionClip::load(&out).unwrap();
        assert_eq!(back, clip, "{}", dir.display());
        assert_eq!(back.dtype(), clip.dtype());
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn hdmi_clip_is_float64_with_bool_contact() {
    let Some(_) = real_clips() else { return };
    let dir = shared_dir().join("data/hdmi-motions/sub1_suitcase_011");
    if !dir.is_dir() {
        println!("SKIP: {} absent", dir.display());
        return;
    }
    let raw = npy::read_npz(&dir.join(MOTION_NPZ)).unwrap();
    assert_eq!(raw["object_contact"].dtype(), npy::Dtype::Bool);
    assert_eq!(raw["body_pos_w"].dtype(), npy::Dtype::F64);
    let clip = MotionClip::load(&dir).unwrap();
    assert_eq!(clip.num_frames(), 472);
    assert_eq!(clip.object_body_names(), ["suitcase".to_string()]);
    assert_eq!(clip.dtype(), FloatDtype::F64);
    assert!(clip.body_contact(0).is_none());
    let flags: f64 = (0..clip.num_frames())
        .map(|t| clip.object_contact(t)[0])
        .sum();
    assert!(flags > 0.0 && flags < clip.num_frames() as f64);
}

#[test]
fn synthetic_clip_round_trips_in_both_dtypes() {
    let clip = MotionClip::from_parts(synthetic_parts()).unwrap();
    let dir = temp_dir("synthetic");
    clip.save(&dir).unwrap();
    assert_eq!(MotionClip::load(&dir).unwrap(), clip);
    // Values representable in f32 survive an f32 round trip exactly.
    let mut p = synthetic_parts();
    p.dtype = FloatDtype::F32;
    for v in p.body_pos_w.iter_mut().flatten() {
        *v = f64::from(*v as f32);
    }
    for v in p.body_quat_w.iter_mut().flatten() {
        *v = f64::from(*v as f32);
    }
    for v in p.joint_pos.iter_mut().chain(p.joint_vel.iter_mut()) {
        *v = f64::from(*v as f32);
    }
    for v in p
        .body_lin_vel_w
        .iter_mut()
        .chain(p.body_ang_vel_w.iter_mut())
        .flatten()
    {
        *v = f64::from(*v as f32);
    }
    for v in p
        .object_points
        .as_mut()
        .unwrap()
        .points
        .iter_mut()
        .flatten()
    {
        *v = f64::from(*v as f32);
    }
    let clip32 = MotionClip::from_parts(p).unwrap();
    clip32.save(&dir).unwrap();
    let raw = npy::read_npz(&dir.join(MOTION_NPZ)).unwrap();
    assert_eq!(raw["body_pos_w"].dtype(), npy::Dtype::F32);
    assert_eq!(MotionClip::load(&dir).unwrap(), clip32);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn accessors_and_slice() {
    let clip = MotionClip::from_parts(synthetic_parts()).unwrap();
    assert_eq!(clip.num_frames(), 5);
    assert_eq!(clip.num_bodies(), 29);
    assert_eq!(clip.num_joints(), 30);
    assert_eq!(clip.object_body_names(), ["box".to_string()]);
    assert_eq!(clip.object_joint_names(), ["lid_joint".to_string()]);
    assert_eq!(clip.body_index("box"), Some(28));
    assert_eq!(clip.body_index("nope"), None);
    assert_eq!(clip.joint_index("lid_joint"), Some(29));
    assert!((clip.dt() - 0.02).abs() < 1e-15);
    assert!((clip.duration_s() - 0.08).abs() < 1e-12);
    let x = 0.01 * 3.0 + 0.1 * 2.0;
    assert_eq!(clip.body_pos_w(3)[2], [x, -x, 0.7]);

    let s = clip.slice(2..4).unwrap();
    assert_eq!(s.num_frames(), 2);
    assert_eq!(s.body_pos_w(0), clip.body_pos_w(2));
    assert_eq!(s.body_quat_w(1), clip.body_quat_w(3));
    assert_eq!(s.joint_pos(1), clip.joint_pos(3));
    assert_eq!(s.joint_vel(0), clip.joint_vel(2));
    assert_eq!(s.object_contact(0), clip.object_contact(2));
    assert_eq!(s.feet_contact(1), clip.feet_contact(3));
    assert_eq!(s.object_points(), clip.object_points());
    for bad in [3..3, 4..6] {
        let msg = clip.slice(bad.clone()).unwrap_err().to_string();
        assert!(msg.contains("frames") && msg.contains("0..5"), "{msg}");
    }
}

#[test]
fn validate_names_against_scene() {
    let clip = MotionClip::from_parts(synthetic_parts()).unwrap();
    let mut bodies: Vec<&str> = vec!["world"];
    bodies.extend(TRACKED_BODY_NAMES);
    bodies.push("box");
    let mut joints: Vec<&str> = JOINT_NAMES.to_vec();
    joints.push("lid_joint");
    clip.validate_names_against(&bodies, &joints).unwrap();

    let msg = clip
        .validate_names_against(&bodies[..bodies.len() - 1], &joints)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("body_names[28]") && msg.contains("`box`"),
        "{msg}"
    );
    let msg = clip
        .validate_names_against(&bodies, &JOINT_NAMES)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("joint_names[29]") && msg.contains("`lid_joint`"),
        "{msg}"
    );
}

#[test]
fn from_parts_rejects_inconsistent_lengths() {
    let mut p = synthetic_parts();
    p.joint_vel.pop();
    let msg = MotionClip::from_parts(p).unwrap_err().to_string();
    assert!(
        msg.contains("<in-memory clip>")
            && msg.contains("key `joint_vel`")
            && msg.contains("150 = 5 × 30"),
        "{msg}"
    );
}

#[test]
fn rejects_wrong_shape() {
    let dir = broken_clip("shape", |a, _| {
        let pos = a.get_mut("body_pos_w").unwrap();
        let data = f64_data(pos);
        // Drop the last body of every frame: [5, 29, 3] -> [5, 28, 3].
        let kept: Vec<f64> = data
            .chunks(29 * 3)
            .flat_map(|f| f[..28 * 3].to_vec())
            .collect();
        *data = kept;
        pos.shape = vec![5, 28, 3];
    });
    let msg = load_err(&dir);
    assert!(msg.contains("motion.npz: key `body_pos_w`"), "{msg}");
    assert!(
        msg.contains("expected shape [T, 29, 3] with T = 5"),
        "{msg}"
    );
    assert!(msg.contains("found [5, 28, 3]"), "{msg}");
}

#[test]
fn rejects_frame_count_mismatch() {
    let dir = broken_clip("frames", |a, _| {
        let jp = a.get_mut("joint_pos").unwrap();
        f64_data(jp).truncate(4 * 30);
        jp.shape = vec![4, 30];
    });
    let msg = load_err(&dir);
    assert!(
        msg.contains("key `joint_pos`")
            && msg.contains("expected shape [T, 30] with T = 5")
            && msg.contains("found [4, 30]"),
        "{msg}"
    );
}

#[test]
fn rejects_nan() {
    let dir = broken_clip("nan", |a, _| {
        // Frame 2, body 3, y.
        f64_data(a.get_mut("body_lin_vel_w").unwrap())[(2 * 29 + 3) * 3 + 1] = f64::NAN;
    });
    let msg = load_err(&dir);
    assert!(msg.contains("motion.npz: key `body_lin_vel_w`"), "{msg}");
    assert!(
        msg.contains("expected finite values, found NaN at index [2, 3, 1]"),
        "{msg}"
    );
}

#[test]
fn rejects_unknown_robot_body_name() {
    let dir = broken_clip("name", |_, meta| {
        meta["body_names"][5] = serde_json::Value::from("left_ankle_link");
    });
    let msg = load_err(&dir);
    assert!(msg.contains("meta.json: field `body_names[5]`"), "{msg}");
    assert!(
        msg.contains("expected `left_ankle_pitch_link`") && msg.contains("found `left_ankle_link`"),
        "{msg}"
    );
}

#[test]
fn rejects_non_unit_quaternion() {
    let dir = broken_clip("quat", |a, _| {
        let q = f64_data(a.get_mut("body_quat_w").unwrap());
        // Frame 1, body 28 (box): scale w,x,y,z by 1.01.
        let i = (29 + 28) * 4;
        for v in &mut q[i..i + 4] {
            *v *= 1.01;
        }
    });
    let msg = load_err(&dir);
    assert!(msg.contains("motion.npz: key `body_quat_w`"), "{msg}");
    assert!(
        msg.contains("expected unit quaternions (|‖q‖ − 1| < 0.001)"),
        "{msg}"
    );
    assert!(msg.contains("at frame 1, body 28 (`box`)"), "{msg}");
}

#[test]
fn rejects_missing_key() {
    let dir = broken_clip("missing", |a, _| {
        a.remove("joint_vel");
    });
    let msg = load_err(&dir);
    assert!(msg.contains("motion.npz: key `joint_vel`"), "{msg}");
    assert!(
        msg.contains("expected a required array") && msg.contains("found no such key"),
        "{msg}"
    );
}

#[test]
fn rejects_bad_fps_and_missing_meta_field() {
    let dir = broken_clip("fps", |_, meta| {
        meta["fps"] = serde_json::Value::from(0.0);
    });
    let msg = load_err(&dir);
    assert!(
        msg.contains("meta.json: field `fps`: expected a finite number > 0, found 0"),
        "{msg}"
    );

    let dir = broken_clip("nojoints", |_, meta| {
        meta.as_object_mut().unwrap().remove("joint_names");
    });
    let msg = load_err(&dir);
    assert!(
        msg.contains("meta.json: field `joint_names`") && msg.contains("no `joint_names` key"),
        "{msg}"
    );
}

#[test]
fn rejects_object_points_for_wrong_object_count() {
    let dir = broken_clip("points", |a, _| {
        a.insert(
            "object_points".into(),
            NpyArray::from_f64(vec![2, 4, 3], vec![0.0; 24]),
        );
    });
    let msg = load_err(&dir);
    assert!(
        msg.contains("key `object_points`")
            && msg.contains("expected shape [1, P, 3]")
            && msg.contains("found [2, 4, 3]"),
        "{msg}"
    );
}

#[test]
fn keeps_unknown_keys() {
    let dir = broken_clip("extra", |a, meta| {
        a.insert("fps".into(), NpyArray::from_f64(vec![1], vec![50.0]));
        meta["source"] = serde_json::Value::from("mocap");
    });
    let clip = MotionClip::load(&dir).unwrap();
    assert_eq!(
        clip.parts().extra_arrays["fps"],
        NpyArray::from_f64(vec![1], vec![50.0])
    );
    assert_eq!(clip.parts().extra_meta["source"], "mocap");
    let out = temp_dir("extra-out");
    clip.save(&out).unwrap();
    assert_eq!(MotionClip::load(&out).unwrap(), clip);
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn saved_haic_clips_match_numpy_bytes() {
    // Saving a loaded float32 HAIC clip reproduces every `.npy` entry byte for byte (same header
    // text and padding as NumPy, same data).
    let Some(dirs) = real_clips() else { return };
    for dir in dirs
        .iter()
        .filter(|d| d.to_string_lossy().contains("haic-motions"))
    {
        let clip = MotionClip::load(dir).unwrap();
        let out = temp_dir("bytes");
        clip.save(&out).unwrap();
        let read = |p: &Path| {
            let mut z = zip::ZipArchive::new(std::fs::File::open(p).unwrap()).unwrap();
            let mut m = BTreeMap::new();
            for i in 0..z.len() {
                let mut e = z.by_index(i).unwrap();
                let mut v = Vec::new();
                std::io::Read::read_to_end(&mut e, &mut v).unwrap();
                m.insert(e.name().to_string(), v);
            }
            m
        };
        assert_eq!(
            read(&out.join(MOTION_NPZ)),
            read(&dir.join(MOTION_NPZ)),
            "{}",
            dir.display()
        );
        std::fs::remove_dir_all(&out).ok();
    }
}
