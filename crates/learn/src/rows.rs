//! Row-major `[rows, features]` `f32` helpers shared by the learners, the policies and the
//! evaluation (the lowest module of the crate: it imports nothing).

/// Concatenates rows: `out[r] = a[r] ++ b[r]` for `a` `[rows, da]`, `b` `[rows, db]`,
/// `out` `[rows, da + db]`.
///
/// # Panics
/// On inconsistent lengths.
pub fn concat_rows(a: &[f32], da: usize, b: &[f32], db: usize, out: &mut [f32]) {
    let rows = a
        .len()
        .checked_div(da)
        .unwrap_or_else(|| b.len() / db.max(1));
    assert!(
        a.len() == rows * da && b.len() == rows * db && out.len() == rows * (da + db),
        "concat_rows: length mismatch"
    );
    for (r, o) in out.chunks_exact_mut(da + db).enumerate() {
        o[..da].copy_from_slice(&a[r * da..(r + 1) * da]);
        o[da..].copy_from_slice(&b[r * db..(r + 1) * db]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concat_rows_interleaves() {
        let mut out = vec![0.0; 10];
        concat_rows(
            &[1.0, 2.0, 3.0, 4.0],
            2,
            &[9.0, 9.5, 9.9, 8.0, 8.5, 8.9],
            3,
            &mut out,
        );
        assert_eq!(out, vec![1.0, 2.0, 9.0, 9.5, 9.9, 3.0, 4.0, 8.0, 8.5, 8.9]);
    }
}
