//! `.npy` / `.npz` reading and writing.

use std::path::PathBuf;

use haic_core::npy::{self, decode_npy, encode_npy, Dtype, NpyArray, NpyData, NpzCompression};

fn temp_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!(
        "haic-core-npy-{tag}-{}-{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn samples() -> Vec<NpyArray> {
    vec![
        NpyArray::from_f32(
            vec![2, 3],
            vec![0.5, -1.25, 3.0, f32::MAX, f32::MIN_POSITIVE, 0.0],
        ),
        NpyArray::from_f64(vec![3, 1, 2], vec![1.0, 2.0, 3.0, -4.5, 1e-300, 6.0]),
        NpyArray {
            shape: vec![4],
            data: NpyData::Bool(vec![true, false, false, true]),
        },
        NpyArray {
            shape: vec![2, 2],
            data: NpyData::I64(vec![1, -2, i64::MAX, 0]),
        },
        NpyArray {
            shape: vec![3],
            data: NpyData::I32(vec![7, -8, 9]),
        },
        NpyArray::from_f64(vec![0, 3], vec![]),
    ]
}

/// A `.npy` file with a hand-written header (`version` 1 or 2).
fn handmade(version: u8, header: &str, payload: &[u8]) -> Vec<u8> {
    let mut out = b"\x93NUMPY".to_vec();
    out.push(version);
    out.push(0);
    if version == 1 {
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    }
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(payload);
    out
}

#[test]
fn encode_decode_round_trip_every_dtype() {
    for a in samples() {
        let bytes = encode_npy(&a);
        assert_eq!(decode_npy(&bytes).unwrap(), a);
    }
}

#[test]
fn decodes_version_2_header() {
    let payload: Vec<u8> = [1.5f64, -2.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let bytes = handmade(
        2,
        "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }\n",
        &payload,
    );
    let a = decode_npy(&bytes).unwrap();
    assert_eq!(a, NpyArray::from_f64(vec![2], vec![1.5, -2.0]));
}

#[test]
fn rejects_fortran_order() {
    let bytes = handmade(
        1,
        "{'descr': '<f4', 'fortran_order': True, 'shape': (1, 2), }\n",
        &[0; 8],
    );
    let e = decode_npy(&bytes).unwrap_err();
    assert_eq!(e.part, "fortran_order");
    assert!(e.to_string().contains("expected False (C order"), "{e}");
}

#[test]
fn rejects_big_endian_and_short_data() {
    let bytes = handmade(
        1,
        "{'descr': '>f4', 'fortran_order': False, 'shape': (1,), }\n",
        &[0; 4],
    );
    let e = decode_npy(&bytes).unwrap_err();
    assert_eq!(e.part, "descr");
    assert!(e.found.contains(">f4"), "{e}");
    let bytes = handmade(
        1,
        "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }\n",
        &[0; 8],
    );
    let e = decode_npy(&bytes).unwrap_err();
    assert_eq!(e.part, "data");
    assert!(
        e.to_string().contains("expected 12 bytes") && e.to_string().contains("found 8 bytes"),
        "{e}"
    );
    let e = decode_npy(b"PK\x03\x04 not numpy").unwrap_err();
    assert_eq!(e.part, "magic");
}

#[test]
fn npy_file_round_trip_and_error_names_file() {
    let dir = temp_dir("file");
    let path = dir.join("a.npy");
    let a = NpyArray::from_f32(vec![2, 2], vec![1.0, 2.0, 3.0, 4.0]);
    npy::write_npy(&path, &a).unwrap();
    assert_eq!(npy::read_npy(&path).unwrap(), a);
    // The atomic writer leaves no temporary file behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("a.npy")]);

    std::fs::write(
        &path,
        handmade(
            1,
            "{'descr': '<f4', 'fortran_order': True, 'shape': (1,), }\n",
            &[0; 4],
        ),
    )
    .unwrap();
    let msg = npy::read_npy(&path).unwrap_err().to_string();
    assert!(
        msg.contains("a.npy") && msg.contains("fortran_order"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn npz_round_trip_stored_and_deflated() {
    let dir = temp_dir("npz");
    let arrays = samples();
    let names = ["f4", "f8", "b1", "i8", "i4", "empty"];
    let entries: Vec<(&str, &NpyArray)> = names.iter().copied().zip(arrays.iter()).collect();
    for (file, c) in [
        ("s.npz", NpzCompression::Stored),
        ("d.npz", NpzCompression::Deflated),
    ] {
        let path = dir.join(file);
        npy::write_npz(&path, &entries, c).unwrap();
        let back = npy::read_npz(&path).unwrap();
        assert_eq!(back.len(), names.len());
        for (name, a) in &entries {
            assert_eq!(&back[*name], *a, "{file} {name}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn npz_error_names_archive_and_key() {
    let dir = temp_dir("npzbad");
    let path = dir.join("bad.npz");
    let bad = handmade(
        1,
        "{'descr': '<c8', 'fortran_order': False, 'shape': (1,), }\n",
        &[0; 8],
    );
    let mut w = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    w.start_file("weird.npy", zip::write::SimpleFileOptions::default())
        .unwrap();
    std::io::Write::write_all(&mut w, &bad).unwrap();
    w.finish().unwrap();
    let msg = npy::read_npz(&path).unwrap_err().to_string();
    assert!(
        msg.contains("bad.npz: key `weird`") && msg.contains("descr") && msg.contains("'<c8'"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn float_conversion() {
    let b = NpyArray {
        shape: vec![2],
        data: NpyData::Bool(vec![true, false]),
    };
    assert_eq!(b.to_f64_vec(), vec![1.0, 0.0]);
    let f = b.to_float(Dtype::F32);
    assert_eq!(f, NpyArray::from_f32(vec![2], vec![1.0, 0.0]));
    assert_eq!(f.dtype().descr(), "<f4");
}
