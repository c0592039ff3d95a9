//! Unit tests of the `.npy` / `.npz` reader and writer.

use super::*;

#[test]
fn header_is_padded_to_64() {
    let a = NpyArray::from_f32(vec![2, 3], vec![0.0; 6]);
    let b = encode_npy(&a);
    assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
    let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((10 + hl) % 64, 0);
    assert_eq!(b[10 + hl - 1], b'\n');
    let text = std::str::from_utf8(&b[10..10 + hl]).unwrap();
    assert!(
        text.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"),
        "{text}"
    );
}

#[test]
fn one_and_zero_dimensional_shapes() {
    let a = NpyArray::from_f64(vec![3], vec![1.0, 2.0, 3.0]);
    assert!(header_text(&a).contains("'shape': (3,)"));
    let s = NpyArray::from_f64(vec![], vec![7.0]);
    assert!(header_text(&s).contains("'shape': ()"));
    assert_eq!(decode_npy(&encode_npy(&s)).unwrap(), s);
}

#[test]
fn parses_python2_style_and_reordered_header() {
    let text = b"{'shape': (2L, 1L), 'fortran_order': False, 'descr': '<i8'}";
    let h = parse_header(text).unwrap();
    assert_eq!(h.shape, vec![2, 1]);
    assert_eq!(h.dtype, Dtype::I64);
}
