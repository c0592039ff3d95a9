//! Real clips re-saved in the other layouts the `.npy` format allows — Fortran order, big-endian,
//! integer and bool labels, deflated entries — load bit for bit as the originals. The re-saves are
//! written here, by a writer of this test (not the library's), into a temporary folder.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use haic_core::motion::{MotionClip, META_JSON, MOTION_NPZ};
use haic_core::npy::{self, encode_npy, NpyArray};

fn shared_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

/// A shared clip folder, or `None` (and a SKIP line) when `../shared` does not hold it.
fn shared_clip(rel: &str) -> Option<PathBuf> {
    let dir = shared_dir().join("data").join(rel);
    if dir.join(MOTION_NPZ).is_file() {
        Some(dir)
    } else {
        println!("SKIP: {} absent", dir.display());
        None
    }
}

fn temp_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!(
        "haic-core-anynpy-{tag}-{}-{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// How one array is re-saved.
#[derive(Debug, Clone, Copy)]
struct Layout {
    fortran: bool,
    big_endian: bool,
}

/// The little-endian C-order element bytes of `a` (the payload the library's writer emits).
fn le_payload(a: &NpyArray) -> Vec<u8> {
    let bytes = encode_npy(a);
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    bytes[10 + header_len..].to_vec()
}

/// A version-1.0 `.npy` file, written independently of the library: `descr` as given, the header
/// padded with spaces and `\n` to a multiple of 64 bytes, `elems` (little-endian, C order, `esize`
/// bytes each) byte-swapped for big-endian and scattered to Fortran positions for Fortran order.
fn npy_file(shape: &[usize], descr: &str, esize: usize, elems: &[u8], layout: Layout) -> Vec<u8> {
    let count: usize = shape.iter().product();
    assert_eq!(elems.len(), count * esize);
    let mut out_elems = vec![0u8; elems.len()];
    // Fortran position of C-order element c: unravel c (last axis fastest), weight axis k by the
    // product of the dimensions before it.
    for c in 0..count {
        let mut rest = c;
        let mut f = 0;
        let mut weights = Vec::with_capacity(shape.len());
        let mut w = 1;
        for &d in shape {
            weights.push(w);
            w *= d;
        }
        for k in (0..shape.len()).rev() {
            let i = rest % shape[k];
            rest /= shape[k];
            f += i * weights[k];
        }
        let dst = if layout.fortran { f } else { c };
        let mut e = elems[c * esize..(c + 1) * esize].to_vec();
        if layout.big_endian {
            e.reverse();
        }
        out_elems[dst * esize..(dst + 1) * esize].copy_from_slice(&e);
    }
    let order = match (esize, layout.big_endian) {
        (1, _) => "|",
        (_, true) => ">",
        (_, false) => "<",
    };
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let fortran = if layout.fortran { "True" } else { "False" };
    let mut header = format!(
        "{{'descr': '{order}{descr}', 'fortran_order': {fortran}, 'shape': {shape_text}, }}"
    );
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&out_elems);
    out
}

/// A float array re-saved in `layout`, same dtype.
fn float_entry(a: &NpyArray, layout: Layout) -> Vec<u8> {
    let descr = &a.dtype().descr()[1..];
    npy_file(&a.shape, descr, a.dtype().size(), &le_payload(a), layout)
}

/// A 0/1 label array re-saved as `descr` (`b1`, `i1` … `u8`) in `layout`.
fn label_entry(a: &NpyArray, descr: &str, layout: Layout) -> Vec<u8> {
    let esize: usize = descr[1..].parse().unwrap();
    let elems: Vec<u8> = a
        .to_f64_vec()
        .iter()
        .flat_map(|&v| {
            assert!(v == 0.0 || v == 1.0, "label {v}");
            // Two's complement little-endian, truncated: right for 0/1 in every width and sign.
            (v as i64).to_le_bytes()[..esize].to_vec()
        })
        .collect();
    npy_file(&a.shape, descr, esize, &elems, layout)
}

/// Writes a clip folder: `meta.json` copied from `src`, `motion.npz` from raw `.npy` entries.
fn write_clip(dir: &Path, src: &Path, entries: &[(String, Vec<u8>)], deflate: bool) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::copy(src.join(META_JSON), dir.join(META_JSON)).unwrap();
    let method = if deflate {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    let opts = zip::write::SimpleFileOptions::default().compression_method(method);
    let mut w = zip::ZipWriter::new(std::fs::File::create(dir.join(MOTION_NPZ)).unwrap());
    for (key, bytes) in entries {
        w.start_file(format!("{key}.npy"), opts).unwrap();
        w.write_all(bytes).unwrap();
    }
    w.finish().unwrap();
}

/// Every `f64` a clip holds, as bits, in a fixed order (arrays, contacts, points).
fn clip_bits(c: &MotionClip) -> Vec<u64> {
    let p = c.parts();
    let mut v: Vec<f64> = Vec::new();
    for a in [&p.body_pos_w, &p.body_lin_vel_w, &p.body_ang_vel_w] {
        v.extend(a.iter().flatten());
    }
    v.extend(p.body_quat_w.iter().flatten());
    v.extend(&p.joint_pos);
    v.extend(&p.joint_vel);
    v.extend(&p.object_contact);
    v.extend(p.body_contact.iter().flatten());
    v.extend(p.feet_contact.iter().flatten());
    if let Some(op) = &p.object_points {
        v.extend(op.points.iter().flatten());
    }
    v.push(p.fps);
    v.into_iter().map(f64::to_bits).collect()
}

fn assert_same_clip(a: &MotionClip, b: &MotionClip, what: &str) {
    assert_eq!(a.num_frames(), b.num_frames(), "{what}");
    assert_eq!(a.body_names(), b.body_names(), "{what}");
    assert_eq!(a.joint_names(), b.joint_names(), "{what}");
    assert_eq!(a.dtype(), b.dtype(), "{what}");
    assert_eq!(
        a.parts().body_contact.is_some(),
        b.parts().body_contact.is_some(),
        "{what}"
    );
    let (x, y) = (clip_bits(a), clip_bits(b));
    assert_eq!(x.len(), y.len(), "{what}");
    if let Some(i) = x.iter().zip(&y).position(|(p, q)| p != q) {
        panic!(
            "{what}: value {i} differs: {} vs {}",
            f64::from_bits(x[i]),
            f64::from_bits(y[i])
        );
    }
    assert_eq!(a, b, "{what}");
}

const LABEL_KEYS: [&str; 3] = ["object_contact", "body_contact", "feet_contact"];

fn raw_arrays(dir: &Path) -> BTreeMap<String, NpyArray> {
    npy::read_npz(&dir.join(MOTION_NPZ)).unwrap()
}

#[test]
fn fortran_and_big_endian_resaves_of_shared_clips_load_bit_equal() {
    let layouts = [
        Layout {
            fortran: true,
            big_endian: false,
        },
        Layout {
            fortran: false,
            big_endian: true,
        },
        Layout {
            fortran: true,
            big_endian: true,
        },
    ];
    let mut checked = 0;
    for rel in [
        "haic-motions/box_1",
        "haic-motions/push_cart",
        "hdmi-motions/sub1_suitcase_011",
    ] {
        let Some(src) = shared_clip(rel) else {
            continue;
        };
        let original = MotionClip::load(&src).unwrap();
        let raw = raw_arrays(&src);
        for layout in layouts {
            let entries: Vec<(String, Vec<u8>)> = raw
                .iter()
                .map(|(k, a)| (k.clone(), float_entry(a, layout)))
                .collect();
            // The re-save really is in the other layout (bytes differ from the library's writer).
            let pos = &entries.iter().find(|(k, _)| k == "body_pos_w").unwrap().1;
            assert_ne!(pos, &encode_npy(&raw["body_pos_w"]), "{rel} {layout:?}");
            let dir = temp_dir("layout");
            write_clip(&dir, &src, &entries, false);
            let back = MotionClip::load(&dir).unwrap_or_else(|e| panic!("{rel} {layout:?}: {e}"));
            assert_same_clip(&back, &original, &format!("{rel} {layout:?}"));
            // Each raw array is bit-equal too (the library's writer emits identical bytes).
            for (k, a) in raw_arrays(&dir) {
                assert_eq!(encode_npy(&a), encode_npy(&raw[&k]), "{rel} {layout:?} {k}");
            }
            std::fs::remove_dir_all(&dir).ok();
            checked += 1;
        }
    }
    println!("{checked} re-saves checked");
}

#[test]
fn bool_and_integer_label_arrays_load_as_the_float_labels() {
    let Some(src) = shared_clip("haic-motions/box_1") else {
        return;
    };
    let original = MotionClip::load(&src).unwrap();
    let raw = raw_arrays(&src);
    let descrs = ["b1", "i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8"];
    for (n, descr) in descrs.iter().enumerate() {
        // Alternate the layouts so that every width meets both byte orders and both orders.
        let layout = Layout {
            fortran: n % 2 == 0,
            big_endian: n % 3 != 0,
        };
        let entries: Vec<(String, Vec<u8>)> = raw
            .iter()
            .map(|(k, a)| {
                let bytes = if LABEL_KEYS.contains(&k.as_str()) {
                    label_entry(a, descr, layout)
                } else {
                    float_entry(
                        a,
                        Layout {
                            fortran: false,
                            big_endian: false,
                        },
                    )
                };
                (k.clone(), bytes)
            })
            .collect();
        let dir = temp_dir("labels");
        write_clip(&dir, &src, &entries, n % 2 == 1);
        let back = MotionClip::load(&dir).unwrap_or_else(|e| panic!("{descr}: {e}"));
        assert_same_clip(&back, &original, descr);
        let reread = raw_arrays(&dir);
        assert_eq!(
            reread["feet_contact"].dtype().descr()[1..],
            **descr,
            "{descr}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
    // The labels are not all one value, so a wrong transpose would show.
    let feet: f64 = (0..original.num_frames())
        .map(|t| original.feet_contact(t).unwrap()[0])
        .sum();
    assert!(feet > 0.0 && feet < original.num_frames() as f64, "{feet}");
}

#[test]
fn deflated_resave_loads_equal_and_is_smaller() {
    let Some(src) = shared_clip("haic-motions/box_1") else {
        return;
    };
    let original = MotionClip::load(&src).unwrap();
    let raw = raw_arrays(&src);
    let entries: Vec<(String, Vec<u8>)> = raw
        .iter()
        .map(|(k, a)| (k.clone(), encode_npy(a)))
        .collect();
    let dir = temp_dir("deflate");
    write_clip(&dir, &src, &entries, true);
    let stored = std::fs::metadata(src.join(MOTION_NPZ)).unwrap().len();
    let deflated = std::fs::metadata(dir.join(MOTION_NPZ)).unwrap().len();
    assert!(deflated < stored, "{deflated} vs {stored}");
    let back = MotionClip::load(&dir).unwrap();
    assert_same_clip(&back, &original, "deflated");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_float_array_stored_as_integers_is_refused_naming_the_key() {
    let Some(src) = shared_clip("haic-motions/box_1") else {
        return;
    };
    let raw = raw_arrays(&src);
    let entries: Vec<(String, Vec<u8>)> = raw
        .iter()
        .map(|(k, a)| {
            let bytes = if k == "joint_pos" {
                let zeros = NpyArray::from_f64(a.shape.clone(), vec![0.0; a.len()]);
                label_entry(
                    &zeros,
                    "i4",
                    Layout {
                        fortran: false,
                        big_endian: true,
                    },
                )
            } else {
                encode_npy(a)
            };
            (k.clone(), bytes)
        })
        .collect();
    let dir = temp_dir("intpos");
    write_clip(&dir, &src, &entries, false);
    let msg = MotionClip::load(&dir).unwrap_err().to_string();
    assert!(
        msg.contains("motion.npz") && msg.contains("joint_pos") && msg.contains("float dtype"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
