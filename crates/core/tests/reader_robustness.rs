//! Robustness of the clip readers: real clips (and a synthetic one, so the test runs without
//! `../shared`) are mutated thousands of times with a seeded generator — zip bytes, `.npy` header
//! bytes, shapes (huge ones included), dtypes, byte order and Fortran flags, versions and header
//! lengths, truncation and extension, NaN/Inf values, missing/duplicated/renamed entries, broken or
//! odd `meta.json` — and every case must end in a clean `Err` that names `motion.npz` or `meta.json`,
//! or in a clip that passes validation again. Never a panic (`catch_unwind`), never a case slower
//! than a second, and never an allocation larger than a fixed multiple of the input's bytes (a
//! counting global allocator records the largest single request): nothing is sized by a header.

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use haic_core::error::CoreError;
use haic_core::math::quat_from_axis_angle;
use haic_core::motion::{FloatDtype, MotionClip, MotionParts, ObjectPoints, META_JSON, MOTION_NPZ};
use haic_core::npy::{self, encode_npy, NpyArray};
use haic_core::robot::{JOINT_NAMES, TRACKED_BODY_NAMES};

// ---------------------------------------------------------------------------------------------
// The largest single allocation since the last reset.

struct Counting;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Largest single allocation of a case may be this many times the case's input bytes (+ 1 MiB):
/// a `u1` label array widened to `f64` is 8 × its bytes, nothing else more.
const ALLOC_FACTOR: usize = 8;

// ---------------------------------------------------------------------------------------------
// A seeded generator (SplitMix64).

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

// ---------------------------------------------------------------------------------------------
// Sources.

/// A clip as the bytes of its files, its npz split into raw `.npy` entries.
struct Source {
    name: String,
    meta: Vec<u8>,
    entries: Vec<(String, Vec<u8>)>,
    deflate: bool,
    frames: usize,
}

fn zip_entries(npz: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(npz)).unwrap();
    (0..z.len())
        .map(|i| {
            let mut e = z.by_index(i).unwrap();
            let mut bytes = Vec::new();
            e.read_to_end(&mut bytes).unwrap();
            (e.name().trim_end_matches(".npy").to_string(), bytes)
        })
        .collect()
}

fn build_npz(entries: &[(String, Vec<u8>)], deflate: bool) -> Vec<u8> {
    let method = if deflate {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    // Fastest deflate level: the cases are about decoding.
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(method)
        .compression_level(deflate.then_some(1));
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (key, bytes) in entries {
        w.start_file(format!("{key}.npy"), opts).unwrap();
        w.write_all(bytes).unwrap();
    }
    w.finish().unwrap().into_inner()
}

fn shared_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
}

/// A small valid clip: 6 frames, the robot bodies and a box, the robot joints.
fn synthetic() -> Source {
    let t = 6;
    let mut body_names: Vec<String> = TRACKED_BODY_NAMES.iter().map(|s| s.to_string()).collect();
    body_names.push("box".into());
    let joint_names: Vec<String> = JOINT_NAMES.iter().map(|s| s.to_string()).collect();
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
        joint_pos: vec![0.1; t * j],
        joint_vel: vec![0.0; t * j],
        object_contact_cols: 1,
        object_contact: (0..t).map(|f| (f % 2) as f64).collect(),
        body_contact: Some(vec![0.0; t * 8]),
        feet_contact: Some(vec![1.0; t * 2]),
        object_points: Some(ObjectPoints {
            num_objects: 1,
            points_per_object: 8,
            points: (0..8).map(|k| [0.01 * k as f64, 0.1, -0.1]).collect(),
        }),
        extra_meta: Default::default(),
        extra_arrays: BTreeMap::new(),
        dtype: FloatDtype::F32,
    };
    for f in 0..t {
        for k in 0..b {
            p.body_pos_w.push([0.01 * f as f64, 0.1 * k as f64, 0.7]);
            p.body_quat_w
                .push(quat_from_axis_angle([0.0, 0.0, 1.0], 0.1 * (f + k) as f64));
            p.body_lin_vel_w.push([0.5, 0.0, 0.0]);
            p.body_ang_vel_w.push([0.0, 0.0, 0.1]);
        }
    }
    let clip = MotionClip::from_parts(p).unwrap();
    let dir = std::env::temp_dir().join(format!("haic-robust-{}", std::process::id()));
    clip.save(&dir).unwrap();
    let meta = std::fs::read(dir.join(META_JSON)).unwrap();
    let npz = std::fs::read(dir.join(MOTION_NPZ)).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    Source {
        name: "synthetic".into(),
        meta,
        entries: zip_entries(&npz),
        deflate: false,
        frames: t,
    }
}

/// A shared clip, its frame-major arrays cut to `frames` (fewer bytes, faster cases).
fn shared(rel: &str, frames: usize, deflate: bool) -> Option<Source> {
    let dir = shared_dir().join(rel);
    let npz = std::fs::read(dir.join(MOTION_NPZ)).ok()?;
    let meta = std::fs::read(dir.join(META_JSON)).ok()?;
    let arrays = npy::decode_npz(&dir.join(MOTION_NPZ), &npz).unwrap();
    let t = arrays["body_pos_w"].shape[0];
    let entries = arrays
        .iter()
        .map(|(k, a)| {
            let a: NpyArray = if a.shape.first() == Some(&t) {
                a.slice_rows(0..frames).unwrap()
            } else {
                a.clone()
            };
            (k.clone(), encode_npy(&a))
        })
        .collect();
    Some(Source {
        name: rel.into(),
        meta,
        entries,
        deflate,
        frames,
    })
}

// ---------------------------------------------------------------------------------------------
// Mutations.

/// Start of an entry's payload and the header text, if its preamble is intact.
fn split_npy(bytes: &[u8]) -> Option<(usize, String)> {
    if bytes.len() < 10 {
        return None;
    }
    let (len_bytes, start) = if bytes[6] == 1 { (2, 10) } else { (4, 12) };
    let hl = bytes[8..8 + len_bytes]
        .iter()
        .rev()
        .fold(0usize, |a, &b| (a << 8) | b as usize);
    let text = String::from_utf8(bytes.get(start..start + hl)?.to_vec()).ok()?;
    Some((start + hl, text))
}

/// An entry with header `text` (version 1, or 2 when long) and `payload`.
fn with_header(text: &str, payload: &[u8]) -> Vec<u8> {
    let mut out = b"\x93NUMPY".to_vec();
    if text.len() <= u16::MAX as usize {
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(text.len() as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&[2, 0]);
        out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    }
    out.extend_from_slice(text.as_bytes());
    out.extend_from_slice(payload);
    out
}

/// Replaces the value of `key` in a header dict text (up to the next `, '` or `}`).
fn replace_field(text: &str, key: &str, value: &str) -> String {
    let tag = format!("'{key}': ");
    let Some(i) = text.find(&tag) else {
        return text.to_string();
    };
    let start = i + tag.len();
    let rest = &text[start..];
    let end = if rest.starts_with('(') {
        rest.find(')').map(|e| e + 1).unwrap_or(rest.len())
    } else {
        rest.find(", ").unwrap_or(rest.len())
    };
    format!("{}{}{}", &text[..start], value, &text[start + end..])
}

const DIMS: [&str; 16] = [
    "0",
    "1",
    "2",
    "3",
    "4",
    "8",
    "29",
    "128",
    "2147483648",
    "4294967296",
    "1099511627776",
    "9223372036854775807",
    "18446744073709551615",
    "100000000000000000000000",
    "-1",
    "3L",
];

const DESCRS: [&str; 22] = [
    "'<f4'",
    "'<f8'",
    "'>f4'",
    "'>f8'",
    "'|b1'",
    "'?'",
    "'<i4'",
    "'>i8'",
    "'|u1'",
    "'<u2'",
    "'=f8'",
    "'f4'",
    "'<f2'",
    "'<c8'",
    "'|O'",
    "'<U3'",
    "'|V4'",
    "'<M8[s]'",
    "'x'",
    "''",
    "[('a', '<f4')]",
    "3",
];

const SPECIAL_FLOATS: [f64; 7] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e300,
    -0.0,
    f64::MIN_POSITIVE,
    2.0,
];

/// One mutated case: the bytes of `meta.json` and `motion.npz`, and what was done.
fn mutate(src: &Source, rng: &mut Rng) -> (Vec<u8>, Vec<u8>, String) {
    let mut meta = src.meta.clone();
    let mut entries = src.entries.clone();
    let kind = rng.below(16);
    let e = rng.below(entries.len());
    let key = entries[e].0.clone();
    let mut what = String::new();
    let mut npz_override: Option<Vec<u8>> = None;
    match kind {
        // Raw bytes of the archive (CRC, local headers, central directory, deflate stream).
        0 => {
            let mut npz = build_npz(&entries, src.deflate);
            let n = 1 + rng.below(8);
            for _ in 0..n {
                let i = rng.below(npz.len());
                npz[i] = rng.next() as u8;
            }
            what = format!("zip: {n} random bytes");
            npz_override = Some(npz);
        }
        1 => {
            let mut npz = build_npz(&entries, src.deflate);
            // Mostly near the end, where the central directory lives.
            let cut = if rng.below(2) == 0 {
                npz.len() - 1 - rng.below(200.min(npz.len() - 1))
            } else {
                rng.below(npz.len())
            };
            npz.truncate(cut);
            what = format!("zip: truncated to {cut}");
            npz_override = Some(npz);
        }
        // Header bytes of one entry.
        2 => {
            let bytes = &mut entries[e].1;
            let n = 1 + rng.below(4);
            for _ in 0..n {
                let i = rng.below(bytes.len().min(128));
                bytes[i] = *rng.pick(b"()[]{},:' 0123456789\x00\xffTFLN<>|fiub\n");
            }
            what = format!("{key}: {n} header bytes");
        }
        // Shape.
        3 => {
            if let Some((start, text)) = split_npy(&entries[e].1) {
                let dims = 1 + rng.below(4);
                let shape: Vec<String> = (0..dims)
                    .map(|_| {
                        if rng.below(3) == 0 {
                            src.frames.to_string()
                        } else {
                            rng.pick(&DIMS).to_string()
                        }
                    })
                    .collect();
                let value = format!("({},)", shape.join(", "));
                let payload = entries[e].1[start..].to_vec();
                entries[e].1 = with_header(&replace_field(&text, "shape", &value), &payload);
                what = format!("{key}: shape {value}");
            }
        }
        // Dtype, byte order.
        4 => {
            if let Some((start, text)) = split_npy(&entries[e].1) {
                let d = rng.pick(&DESCRS);
                let payload = entries[e].1[start..].to_vec();
                entries[e].1 = with_header(&replace_field(&text, "descr", d), &payload);
                what = format!("{key}: descr {d}");
            }
        }
        // Fortran flag (valid file, transposed values).
        5 => {
            if let Some((start, text)) = split_npy(&entries[e].1) {
                let payload = entries[e].1[start..].to_vec();
                let v = if text.contains("False") {
                    "True"
                } else {
                    "False"
                };
                entries[e].1 = with_header(&replace_field(&text, "fortran_order", v), &payload);
                what = format!("{key}: fortran_order {v}");
            }
        }
        // Version and header length.
        6 => {
            let bytes = &mut entries[e].1;
            if rng.below(2) == 0 {
                bytes[6] = rng.below(5) as u8;
                bytes[7] = rng.below(2) as u8;
                what = format!("{key}: version {}.{}", bytes[6], bytes[7]);
            } else {
                bytes[8] = rng.next() as u8;
                bytes[9] = rng.next() as u8;
                what = format!("{key}: header length {:?}", &bytes[8..10]);
            }
        }
        // Truncation and extension of one entry.
        7 => {
            let bytes = &mut entries[e].1;
            if rng.below(2) == 0 {
                let cut = rng.below(bytes.len());
                bytes.truncate(cut);
                what = format!("{key}: truncated to {cut}");
            } else {
                let n = 1 + rng.below(64);
                bytes.extend((0..n).map(|_| rng.next() as u8));
                what = format!("{key}: {n} bytes appended");
            }
        }
        // NaN, Inf and other special values in a float payload.
        8 => {
            if let Some((start, text)) = split_npy(&entries[e].1) {
                let bytes = &mut entries[e].1;
                let v = *rng.pick(&SPECIAL_FLOATS);
                let (size, b): (usize, Vec<u8>) = if text.contains("<f4") {
                    (4, (v as f32).to_le_bytes().to_vec())
                } else if text.contains("<f8") {
                    (8, v.to_le_bytes().to_vec())
                } else {
                    (1, vec![rng.next() as u8])
                };
                let n = (bytes.len() - start) / size;
                if n > 0 {
                    let i = start + rng.below(n) * size;
                    bytes[i..i + size].copy_from_slice(&b);
                }
                what = format!("{key}: value {v:e}");
            }
        }
        // Random payload bytes.
        9 => {
            let bytes = &mut entries[e].1;
            let n = 1 + rng.below(16);
            for _ in 0..n {
                let i = rng.below(bytes.len());
                bytes[i] = rng.next() as u8;
            }
            what = format!("{key}: {n} random bytes");
        }
        // Entries: dropped, duplicated, renamed, a bogus one added.
        10 => {
            match rng.below(4) {
                0 => {
                    entries.remove(e);
                    what = format!("{key}: dropped");
                }
                1 => {
                    // Another array's bytes under this key (zip refuses duplicate names).
                    let f = rng.below(entries.len());
                    entries[e].1 = entries[f].1.clone();
                    what = format!("{key}: holds {}", entries[f].0);
                }
                2 => {
                    entries[e].0 = format!("{key}_x");
                    what = format!("{key}: renamed");
                }
                _ => {
                    let junk: Vec<u8> = (0..rng.below(100)).map(|_| rng.next() as u8).collect();
                    entries.push(("junk".into(), junk));
                    what = "junk entry".into();
                }
            }
        }
        // meta.json bytes.
        11 => {
            let n = 1 + rng.below(6);
            for _ in 0..n {
                let i = rng.below(meta.len());
                meta[i] = *rng.pick(b"{}[]\",:0123456789.-eE \x00\xff\\nul");
            }
            what = format!("meta: {n} bytes");
        }
        12 => {
            let cut = rng.below(meta.len());
            meta.truncate(cut);
            what = format!("meta: truncated to {cut}");
        }
        // meta.json values.
        13 | 14 => {
            let mut v: serde_json::Value = serde_json::from_slice(&meta).unwrap();
            let obj = v.as_object_mut().unwrap();
            let field = *rng.pick(&["fps", "body_names", "joint_names"]);
            let choice = rng.below(8);
            let new: Option<serde_json::Value> = match (field, choice) {
                ("fps", 0) => None,
                ("fps", c) => Some(
                    [
                        serde_json::json!(0),
                        serde_json::json!(-50.0),
                        serde_json::json!(1e308),
                        serde_json::json!("50"),
                        serde_json::Value::Null,
                        serde_json::json!(1e-300),
                        serde_json::json!(25),
                    ][c - 1]
                        .clone(),
                ),
                (_, 0) => None,
                (f, c) => {
                    let mut names: Vec<serde_json::Value> =
                        obj[f].as_array().cloned().unwrap_or_default();
                    match c {
                        1 => {
                            names.pop();
                        }
                        2 => names.push("extra_body".into()),
                        3 if names.len() > 30 => names.swap(3, 30),
                        4 => names.push(names[0].clone()),
                        5 => {
                            let i = rng.below(names.len());
                            names[i] = serde_json::json!(7);
                        }
                        6 => names.clear(),
                        _ => names.truncate(rng.below(names.len())),
                    }
                    Some(serde_json::Value::Array(names))
                }
            };
            match new {
                Some(x) => {
                    obj.insert(field.into(), x);
                }
                None => {
                    obj.remove(field);
                }
            }
            meta = serde_json::to_vec(&v).unwrap();
            what = format!("meta: {field} variant {choice}");
        }
        // Odd documents: deep nesting, not UTF-8, not an object.
        _ => {
            meta = match rng.below(4) {
                0 => "[".repeat(100_000).into_bytes(),
                1 => vec![0xff, 0xfe, b'{', b'}'],
                2 => b"[1, 2, 3]".to_vec(),
                _ => Vec::new(),
            };
            what = "meta: odd document".into();
        }
    }
    let npz = npz_override.unwrap_or_else(|| build_npz(&entries, src.deflate));
    (meta, npz, what)
}

// ---------------------------------------------------------------------------------------------

/// The error's file and field, for the tally.
fn category(e: &CoreError) -> String {
    let file = |p: &Path| {
        p.file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    match e {
        CoreError::Io { path, .. } => format!("{} io", file(path)),
        CoreError::Invalid { path, field, .. } => format!("{} field {field}", file(path)),
        CoreError::InvalidKey { path, key, .. } => format!("{} key {key}", file(path)),
        CoreError::UnknownName { kind, .. } => format!("unknown {kind}"),
    }
}

#[test]
fn mutated_clips_end_in_an_error_or_a_valid_clip() {
    let cases_per_source: usize = std::env::var("HAIC_ROBUST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let mut sources = vec![synthetic()];
    sources.extend(shared("haic-motions/box_1", 60, false));
    sources.extend(shared("hdmi-motions/sub1_suitcase_011", 40, true));
    sources.extend(shared("haic-motions/push_cart", 40, false));
    let dir = Path::new("/clip-under-test");
    let started = Instant::now();
    let (mut ok, mut err, mut cases) = (0usize, 0usize, 0usize);
    let mut panics: Vec<String> = Vec::new();
    let mut tally: BTreeMap<String, usize> = BTreeMap::new();
    let mut kinds_ok: BTreeMap<String, usize> = BTreeMap::new();
    let mut slowest = (Duration::ZERO, String::new());
    let mut worst_ratio = (0.0f64, String::new());
    for (s, src) in sources.iter().enumerate() {
        // Sanity: the unmutated source is a valid clip.
        let npz = build_npz(&src.entries, src.deflate);
        MotionClip::from_bytes(dir, &src.meta, &npz)
            .unwrap_or_else(|e| panic!("{}: {e}", src.name));
        let mut rng = Rng(0x5EED_0000 + s as u64);
        for _ in 0..cases_per_source {
            let (meta, npz, what) = mutate(src, &mut rng);
            let input = meta.len() + npz.len();
            LARGEST.store(0, Ordering::Relaxed);
            // Quiet while the case runs (a panic is reported below, with the case).
            std::panic::set_hook(Box::new(|_| {}));
            let t0 = Instant::now();
            let result = catch_unwind(AssertUnwindSafe(|| {
                MotionClip::from_bytes(dir, &meta, &npz)
            }));
            let took = t0.elapsed();
            drop(std::panic::take_hook());
            let largest = LARGEST.load(Ordering::Relaxed);
            cases += 1;
            if took > slowest.0 {
                slowest = (took, format!("{}: {what}", src.name));
            }
            // Fixed-size buffers (the inflater's 64 KiB window) do not count toward the ratio.
            let ratio = largest.saturating_sub(1 << 17) as f64 / input as f64;
            if ratio >= worst_ratio.0 {
                worst_ratio = (
                    ratio,
                    format!("{}: {what}, {largest} of {input} bytes", src.name),
                );
            }
            assert!(
                largest <= ALLOC_FACTOR * input + (1 << 20),
                "{}: {what}: an allocation of {largest} bytes for {input} input bytes",
                src.name
            );
            match result {
                Err(p) => {
                    let msg = p
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    panics.push(format!("{}: {what}: {msg}", src.name));
                }
                Ok(Ok(clip)) => {
                    ok += 1;
                    *kinds_ok
                        .entry(what.split(':').next().unwrap_or("").to_string())
                        .or_default() += 1;
                    // A loaded clip is a valid clip: it passes validation again.
                    MotionClip::from_parts(clip.parts().clone()).unwrap_or_else(|e| {
                        panic!("{}: {what}: loaded but invalid: {e}", src.name)
                    });
                }
                Ok(Err(e)) => {
                    err += 1;
                    let msg = e.to_string();
                    assert!(
                        msg.contains(MOTION_NPZ) || msg.contains(META_JSON),
                        "{}: {what}: error names neither file: {msg}",
                        src.name
                    );
                    *tally.entry(category(&e)).or_default() += 1;
                }
            }
        }
    }
    let elapsed = started.elapsed();
    println!(
        "{cases} mutated cases over {} sources in {:.2} s: {ok} valid clips, {err} clean errors, {} panics",
        sources.len(),
        elapsed.as_secs_f64(),
        panics.len()
    );
    println!(
        "slowest case {:.1} ms ({}); largest single allocation beyond 128 KiB {:.2} × the input's bytes ({})",
        slowest.0.as_secs_f64() * 1e3,
        slowest.1,
        worst_ratio.0,
        worst_ratio.1
    );
    let mut top: Vec<_> = tally.iter().collect();
    top.sort_by(|a, b| b.1.cmp(a.1));
    for (c, n) in top.iter().take(15) {
        println!("  err {n:5}  {c}");
    }
    for (k, n) in &kinds_ok {
        println!("  ok  {n:5}  {k}");
    }
    assert!(
        panics.is_empty(),
        "{} panics, e.g. {:?}",
        panics.len(),
        &panics[..panics.len().min(5)]
    );
    assert_eq!(ok + err, cases);
    // The mutations reach both outcomes (a generator that only broke meta.json would not).
    assert!(err > cases / 2 && ok > 0, "{ok} ok, {err} err");
    assert!(slowest.0 < Duration::from_secs(1), "{:?}", slowest);
}
