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
fn reads_fortran_order_as_c_order() {
    // A 2 x 3 array [[1, 2, 3], [4, 5, 6]] stored column by column.
    let payload: Vec<u8> = [1.0f32, 4.0, 2.0, 5.0, 3.0, 6.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let bytes = handmade(
        1,
        "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }\n",
        &payload,
    );
    let a = decode_npy(&bytes).unwrap();
    assert_eq!(
        a,
        NpyArray::from_f32(vec![2, 3], vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    );
    // Three axes: element (i, j, k) of a [2, 3, 4] array is at i + 2 j + 6 k in Fortran order.
    let shape = [2usize, 3, 4];
    let mut fortran = [0i16; 24];
    for i in 0..2 {
        for j in 0..3 {
            for k in 0..4 {
                fortran[i + 2 * j + 6 * k] = (100 * i + 10 * j + k) as i16;
            }
        }
    }
    let payload: Vec<u8> = fortran.iter().flat_map(|x| x.to_be_bytes()).collect();
    let bytes = handmade(
        1,
        "{'descr': '>i2', 'fortran_order': True, 'shape': (2, 3, 4), }\n",
        &payload,
    );
    let a = decode_npy(&bytes).unwrap();
    assert_eq!(a.shape, shape.to_vec());
    let want: Vec<i16> = (0..2)
        .flat_map(|i| (0..3).flat_map(move |j| (0..4).map(move |k| (100 * i + 10 * j + k) as i16)))
        .collect();
    assert_eq!(a.data, NpyData::I16(want));
}

#[test]
fn reads_every_integer_width_and_byte_order() {
    let values: [i64; 3] = [0, 1, 100];
    for (descr, dtype) in [
        ("i1", Dtype::I8),
        ("i2", Dtype::I16),
        ("i4", Dtype::I32),
        ("i8", Dtype::I64),
        ("u1", Dtype::U8),
        ("u2", Dtype::U16),
        ("u4", Dtype::U32),
        ("u8", Dtype::U64),
        ("f4", Dtype::F32),
        ("f8", Dtype::F64),
        ("b1", Dtype::Bool),
    ] {
        let size = dtype.size();
        for order in ["<", ">", "|", "=", ""] {
            let big =
                order == ">" || (cfg!(target_endian = "big") && matches!(order, "=" | "" | "|"));
            let payload: Vec<u8> = values
                .iter()
                .flat_map(|&v| {
                    let v = if dtype == Dtype::Bool { v.min(1) } else { v };
                    let le: Vec<u8> = match dtype {
                        Dtype::F32 => (v as f32).to_le_bytes().to_vec(),
                        Dtype::F64 => (v as f64).to_le_bytes().to_vec(),
                        _ => v.to_le_bytes()[..size].to_vec(),
                    };
                    if big {
                        le.into_iter().rev().collect()
                    } else {
                        le
                    }
                })
                .collect();
            let header =
                format!("{{'descr': '{order}{descr}', 'fortran_order': False, 'shape': (3,), }}\n");
            let a = decode_npy(&handmade(1, &header, &payload))
                .unwrap_or_else(|e| panic!("{order}{descr}: {e}"));
            assert_eq!(a.dtype(), dtype, "{order}{descr}");
            let want: Vec<f64> = if dtype == Dtype::Bool {
                vec![0.0, 1.0, 1.0]
            } else {
                vec![0.0, 1.0, 100.0]
            };
            assert_eq!(a.to_f64_vec(), want, "{order}{descr}");
        }
    }
    // Sign and the top byte survive a big-endian read.
    let bytes = handmade(
        1,
        "{'descr': '>i8', 'fortran_order': False, 'shape': (2,), }\n",
        &[(-2i64).to_be_bytes(), i64::MAX.to_be_bytes()].concat(),
    );
    assert_eq!(
        decode_npy(&bytes).unwrap().data,
        NpyData::I64(vec![-2, i64::MAX])
    );
    let bytes = handmade(
        1,
        "{'descr': '?', 'fortran_order': False, 'shape': (2,), }\n",
        &[1, 0],
    );
    assert_eq!(
        decode_npy(&bytes).unwrap().data,
        NpyData::Bool(vec![true, false])
    );
}

#[test]
fn refuses_what_the_format_allows_but_clips_do_not_use() {
    for (descr, why) in [
        ("<c8", "complex"),
        ("<c16", "complex"),
        ("<f2", "half or extended"),
        ("<f16", "half or extended"),
        ("|O", "pickles"),
        ("<U8", "strings"),
        ("|S4", "strings"),
        ("|V8", "strings"),
        ("<M8[s]", "datetimes"),
        ("<i3", "not a NumPy type"),
        ("", "no type"),
    ] {
        let header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': (1,), }}\n");
        let e = decode_npy(&handmade(1, &header, &[0; 16])).unwrap_err();
        assert_eq!(e.part, "descr", "{descr}: {e}");
        assert!(e.found.contains(why), "{descr}: {e}");
        assert!(e.expected.contains("f4, f8, i1"), "{descr}: {e}");
    }
    let e = decode_npy(&handmade(
        1,
        "{'descr': [('x', '<f4'), ('y', '<f4')], 'fortran_order': False, 'shape': (1,), }\n",
        &[0; 8],
    ))
    .unwrap_err();
    assert_eq!(e.part, "descr");
    assert!(e.found.contains("structured"), "{e}");
    // Bool bytes other than 0/1, versions other than x.0, nesting beyond the bound.
    let e = decode_npy(&handmade(
        1,
        "{'descr': '|b1', 'fortran_order': False, 'shape': (2,), }\n",
        &[1, 2],
    ))
    .unwrap_err();
    assert_eq!(e.part, "data");
    let mut v = handmade(
        1,
        "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }\n",
        &[0; 4],
    );
    v[7] = 1;
    assert_eq!(decode_npy(&v).unwrap_err().part, "version");
    let deep = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': {}1{}, }}\n",
        "(".repeat(10_000),
        ")".repeat(10_000)
    );
    let e = decode_npy(&handmade(2, &deep, &[0; 4])).unwrap_err();
    assert_eq!(e.part, "header");
    assert!(e.expected.contains("nested"), "{e}");
}

#[test]
fn refuses_short_long_and_overflowing_data_before_allocating() {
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
    let bytes = handmade(
        1,
        "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }\n",
        &[0; 8],
    );
    assert_eq!(decode_npy(&bytes).unwrap_err().part, "data");
    // 2**32 x 2**32 elements: the count overflows (npyz reads this as an empty array).
    let bytes = handmade(
        1,
        "{'descr': '<f4', 'fortran_order': True, 'shape': (4294967296, 4294967296), }\n",
        &[],
    );
    let e = decode_npy(&bytes).unwrap_err();
    assert_eq!(e.part, "shape");
    assert!(e.found.contains("4294967296"), "{e}");
    // A huge shape that does not overflow is refused by the byte count, not by an allocation.
    let bytes = handmade(
        1,
        "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000, 1000000), }\n",
        &[0; 64],
    );
    let e = decode_npy(&bytes).unwrap_err();
    assert_eq!(e.part, "data");
    assert!(e.found.contains("64 bytes"), "{e}");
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
            "{'descr': '<f4', 'fortran_order': 1, 'shape': (1,), }\n",
            &[0; 4],
        ),
    )
    .unwrap();
    let msg = npy::read_npy(&path).unwrap_err().to_string();
    assert!(
        msg.contains("a.npy") && msg.contains("fortran_order") && msg.contains("True or False"),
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
