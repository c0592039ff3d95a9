//! Elementwise and matrix-vector kernels with runtime CPU-feature dispatch, and the
//! safe wrappers around `gemm` used by the layers.
//!
//! Each kernel is written once as plain Rust that LLVM auto-vectorises, and compiled
//! three times: with AVX-512F (+AVX2/FMA), with AVX2+FMA, and for the baseline target.
//! The variant is chosen at run time from `is_x86_feature_detected!`, so one binary runs
//! everywhere and uses the widest vectors available. Except for `matvec_t_bias` (which uses
//! fused multiply-add where available) every kernel performs the same IEEE operations in
//! every variant, so results are bit-identical across CPUs. `mm_xwt_small` is AVX-512
//! intrinsics where the CPU has them and `gemm` elsewhere.
//!
//! `gemm` does its own runtime dispatch (see `gemm-common`'s `gemm_def!`): AVX-512 kernels
//! when the `x86-v4` feature is compiled in *and* `avx512f` is detected, else AVX2/FMA
//! kernels when `fma` is detected, else scalar kernels.

use std::cell::Cell;
use std::sync::atomic::{AtomicU8, Ordering};

/// Vector instruction set used by this crate's own kernels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// Baseline target features only (SSE2 on x86-64).
    Baseline = 1,
    /// AVX2 + FMA.
    Avx2 = 2,
    /// AVX-512F (+ AVX2 + FMA).
    Avx512 = 3,
}

static DETECTED: AtomicU8 = AtomicU8::new(0);

thread_local! {
    static CAP: Cell<u8> = const { Cell::new(u8::MAX) };
}

fn detect() -> u8 {
    #[cfg(target_arch = "x86_64")]
    {
        let v3 = std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        if v3 && std::arch::is_x86_feature_detected!("avx512f") {
            return SimdLevel::Avx512 as u8;
        }
        if v3 {
            return SimdLevel::Avx2 as u8;
        }
    }
    SimdLevel::Baseline as u8
}

#[inline]
fn level_u8() -> u8 {
    let mut d = DETECTED.load(Ordering::Relaxed);
    if d == 0 {
        d = detect();
        DETECTED.store(d, Ordering::Relaxed);
    }
    d.min(CAP.with(|c| c.get()))
}

/// The level the calling thread's kernels run at: the best the CPU supports, lowered by
/// [`cap_simd_level`] if it was called on this thread.
pub fn simd_level() -> SimdLevel {
    match level_u8() {
        3 => SimdLevel::Avx512,
        2 => SimdLevel::Avx2,
        _ => SimdLevel::Baseline,
    }
}

/// Caps this crate's own kernels on the *calling thread* (and only it) at `level`
/// (never above what the CPU supports). For tests and diagnostics, e.g. to exercise the
/// non-AVX-512 code paths on an AVX-512 machine. Does not affect `gemm`'s dispatch or
/// worker threads spawned by [`crate::Tape`]: use `threads = 1` with it.
pub fn cap_simd_level(level: SimdLevel) {
    CAP.with(|c| c.set(level as u8));
}

/// Defines `fn name(args)` that dispatches to one of three compilations of `body`.
/// `$fma` names a `const bool` usable in the body: true in the AVX2 and AVX-512 variants.
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident<$fma:ident>($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(non_upper_case_globals, clippy::too_many_arguments)]
            fn generic<const $fma: bool>($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx2,fma")]
            #[allow(clippy::too_many_arguments)]
            unsafe fn v4($($arg: $ty),*) $(-> $ret)? { generic::<true>($($arg),*) }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            #[allow(clippy::too_many_arguments)]
            unsafe fn v3($($arg: $ty),*) $(-> $ret)? { generic::<true>($($arg),*) }
            match level_u8() {
                // SAFETY: level 3 is only reported when avx512f, avx2 and fma were detected.
                #[cfg(target_arch = "x86_64")]
                3 => unsafe { v4($($arg),*) },
                // SAFETY: level 2 is only reported when avx2 and fma were detected.
                #[cfg(target_arch = "x86_64")]
                2 => unsafe { v3($($arg),*) },
                _ => generic::<false>($($arg),*),
            }
        }
    };
}

#[inline(always)]
fn select(c: bool, a: f32, b: f32) -> f32 {
    if c {
        a
    } else {
        b
    }
}

/// `exp(x) - 1` for `x <= 0`, branch-free so loops over it vectorise.
///
/// Cody–Waite range reduction `x = n ln2 + r`, `|r| <= ln2/2`, Cephes' degree-5 minimax
/// polynomial for `expm1(r)`, then `2^n (1 + e) - 1 = 2^n e + (2^n - 1)`, which is exact
/// to a few ulp including near 0 (where `n = 0`). Inputs below -87 return ≈ -1.
#[inline(always)]
#[allow(clippy::excessive_precision)] // Cephes' constants, kept verbatim
pub(crate) fn expm1_neg(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23: adding it rounds to an integer
    let x = select(x < -87.0, -87.0, x);
    let x = select(x > 0.0, 0.0, x);
    let t = x * std::f32::consts::LOG2_E + MAGIC;
    let n = t - MAGIC;
    let r = x - n * 0.693_359_375 - n * -2.121_944_4e-4;
    let z = r * r;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 5.000_000_1e-1;
    let e = p * z + r;
    // 2^n from the integer sitting in t's low mantissa bits (n >= -126 here).
    let bits = t.to_bits().wrapping_sub(0x4B40_0000).wrapping_add(127) << 23;
    let s = f32::from_bits(bits);
    s * e + (s - 1.0)
}

/// ELU with alpha = 1: `x` for `x > 0`, `exp(x) - 1` otherwise.
#[inline(always)]
pub fn elu(x: f32) -> f32 {
    select(x > 0.0, x, expm1_neg(x))
}

/// ELU derivative expressed through the ELU *output* `a`: 1 if `a > 0`, else `a + 1`
/// (= exp(x)). Using the output means the forward pass need not keep pre-activations.
#[inline(always)]
pub fn elu_grad_from_output(a: f32) -> f32 {
    select(a > 0.0, 1.0, a + 1.0)
}

#[inline(always)]
fn fmadd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

multiversion! {
    /// `y[r, :] = elu(y[r, :] + b)` for every row; `y` is `[rows, n]`, `b` is `[n]`.
    pub(crate) fn bias_elu<FMA>(y: &mut [f32], b: &[f32]) {
        for row in y.chunks_exact_mut(b.len()) {
            for (v, &bb) in row.iter_mut().zip(b) {
                *v = elu(*v + bb);
            }
        }
    }
}

multiversion! {
    /// `y[r, :] += b` for every row; `y` is `[rows, n]`, `b` is `[n]`.
    pub(crate) fn bias_add<FMA>(y: &mut [f32], b: &[f32]) {
        for row in y.chunks_exact_mut(b.len()) {
            for (v, &bb) in row.iter_mut().zip(b) {
                *v += bb;
            }
        }
    }
}

multiversion! {
    /// In place `g *= elu'(a)` and `db += column sums of g`; `g`, `a` are `[rows, n]`, `db` `[n]`.
    pub(crate) fn elu_backward<FMA>(g: &mut [f32], a: &[f32], db: &mut [f32]) {
        let n = db.len();
        for (grow, arow) in g.chunks_exact_mut(n).zip(a.chunks_exact(n)) {
            for ((gv, &av), d) in grow.iter_mut().zip(arow).zip(db.iter_mut()) {
                let v = *gv * elu_grad_from_output(av);
                *gv = v;
                *d += v;
            }
        }
    }
}

multiversion! {
    /// `db += column sums of g`; `g` is `[rows, n]`, `db` `[n]`.
    pub(crate) fn col_sum_add<FMA>(g: &[f32], db: &mut [f32]) {
        let n = db.len();
        for grow in g.chunks_exact(n) {
            for (d, &v) in db.iter_mut().zip(grow) {
                *d += v;
            }
        }
    }
}

/// Up to this many rows a layer's forward product is [`mm_xwt_small`]'s, above it `gemm`'s
/// (measured, README "Throughput").
pub(crate) const SMALL_BATCH_ROWS: usize = 128;

/// `y[rows, out] = x[rows, in] · Wᵀ` with `W` `[out, in]` (overwrites `y`) for small batches:
/// with AVX-512 (and not capped below it, [`cap_simd_level`]) as dot products of the contiguous
/// rows of `x` and `W`, four outputs by four rows at a time in sixteen 16-lane partial sums, `W`
/// read in place once (no packing; `gemm`'s packing is 57 % of batch-64 acting, README
/// "Throughput"); otherwise by `gemm`. Every output of the AVX-512 path is the same sum in the same
/// order (fused multiply-adds lane-wise over `in / 16` chunks, the tail chunk masked, then
/// `_mm512_reduce_add_ps`), whichever block or edge computes it, so a row's result does not
/// depend on `rows`.
pub(crate) fn mm_xwt_small(
    y: &mut [f32],
    x: &[f32],
    w: &[f32],
    rows: usize,
    n_in: usize,
    n_out: usize,
) {
    assert!(y.len() >= rows * n_out && x.len() >= rows * n_in && w.len() >= n_out * n_in);
    #[cfg(target_arch = "x86_64")]
    if level_u8() == SimdLevel::Avx512 as u8 {
        // SAFETY: level 3 is only reported when avx512f was detected; slice lengths checked above.
        unsafe { avx512_dots(y, x, w, rows, n_in, n_out) };
        return;
    }
    mm_xwt(y, x, w, rows, n_in, n_out);
}

/// The AVX-512 path of [`mm_xwt_small`].
///
/// # Safety
/// The CPU supports AVX-512F; `y`, `x`, `w` hold at least `rows·out`, `rows·in`, `out·in` values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn avx512_dots(y: &mut [f32], x: &[f32], w: &[f32], rows: usize, n_in: usize, n_out: usize) {
    use std::arch::x86_64::*;
    const L: usize = 16;
    let (body, tail) = (n_in - n_in % L, n_in % L);
    let mask: __mmask16 = ((1u32 << tail) - 1) as __mmask16;
    let (xp, wp) = (x.as_ptr(), w.as_ptr());
    // SAFETY (every load below): row `r < rows` of x and row `o < n_out` of w are `n_in` long;
    // chunk offsets `c < body` leave 16 values in the row, the masked tail reads `tail` values.
    let load = |p: *const f32, c: usize| unsafe { _mm512_loadu_ps(p.add(c)) };
    let load_tail = |p: *const f32| unsafe { _mm512_maskz_loadu_ps(mask, p.add(body)) };
    // One output alone: the edge rows and columns, the same sum as in a block.
    let one = |r: usize, o: usize| -> f32 {
        let (xr, wr) = (unsafe { xp.add(r * n_in) }, unsafe { wp.add(o * n_in) });
        let mut acc = _mm512_setzero_ps();
        let mut c = 0;
        while c < body {
            acc = _mm512_fmadd_ps(load(xr, c), load(wr, c), acc);
            c += L;
        }
        if tail > 0 {
            acc = _mm512_fmadd_ps(load_tail(xr), load_tail(wr), acc);
        }
        _mm512_reduce_add_ps(acc)
    };
    let (rb, ob) = (rows - rows % 4, n_out - n_out % 4);
    // Outputs outer, rows inner: four rows of W (4·in values) stay in cache while x streams by.
    for o in (0..ob).step_by(4) {
        let ws: [*const f32; 4] = std::array::from_fn(|j| unsafe { wp.add((o + j) * n_in) });
        for r in (0..rb).step_by(4) {
            let xs: [*const f32; 4] = std::array::from_fn(|i| unsafe { xp.add((r + i) * n_in) });
            let mut acc = [[_mm512_setzero_ps(); 4]; 4];
            let mut c = 0;
            while c < body {
                let wv = [
                    load(ws[0], c),
                    load(ws[1], c),
                    load(ws[2], c),
                    load(ws[3], c),
                ];
                for i in 0..4 {
                    let xv = load(xs[i], c);
                    for j in 0..4 {
                        acc[i][j] = _mm512_fmadd_ps(xv, wv[j], acc[i][j]);
                    }
                }
                c += L;
            }
            if tail > 0 {
                let wv = [
                    load_tail(ws[0]),
                    load_tail(ws[1]),
                    load_tail(ws[2]),
                    load_tail(ws[3]),
                ];
                for i in 0..4 {
                    let xv = load_tail(xs[i]);
                    for j in 0..4 {
                        acc[i][j] = _mm512_fmadd_ps(xv, wv[j], acc[i][j]);
                    }
                }
            }
            for i in 0..4 {
                for j in 0..4 {
                    y[(r + i) * n_out + o + j] = _mm512_reduce_add_ps(acc[i][j]);
                }
            }
        }
        for r in rb..rows {
            for j in 0..4 {
                y[r * n_out + o + j] = one(r, o + j);
            }
        }
    }
    for o in ob..n_out {
        for r in 0..rows {
            y[r * n_out + o] = one(r, o);
        }
    }
}

multiversion! {
    /// `y = b + Σ_i x[i] · Wt[i, :]` with `Wt` `[in, out]` row-major (the *transposed*
    /// weight), `x` `[in]`, `b` and `y` `[out]`. Vectorised along `out` (a plain loop that
    /// LLVM's loop vectorizer handles reliably); four input rows per pass so each load and
    /// store of `y` (kept in L1) serves four multiply-adds.
    pub(crate) fn matvec_t_bias<FMA>(wt: &[f32], x: &[f32], b: &[f32], y: &mut [f32]) {
        let n_out = y.len();
        y.copy_from_slice(b);
        let mut rows = wt.chunks_exact(n_out);
        let mut xs = x.chunks_exact(8);
        for xq in &mut xs {
            let mut r = || rows.next().unwrap()[..n_out].iter();
            let (w0, w1, w2, w3, w4, w5, w6, w7) = (r(), r(), r(), r(), r(), r(), r(), r());
            let xq: [f32; 8] = xq.try_into().unwrap();
            let it = y.iter_mut().zip(w0.zip(w1)).zip(w2.zip(w3)).zip(w4.zip(w5)).zip(w6.zip(w7));
            for ((((yv, (&a0, &a1)), (&a2, &a3)), (&a4, &a5)), (&a6, &a7)) in it {
                let lo = fmadd::<FMA>(xq[3], a3, fmadd::<FMA>(xq[2], a2, fmadd::<FMA>(xq[1], a1, fmadd::<FMA>(xq[0], a0, *yv))));
                *yv = fmadd::<FMA>(xq[7], a7, fmadd::<FMA>(xq[6], a6, fmadd::<FMA>(xq[5], a5, fmadd::<FMA>(xq[4], a4, lo))));
            }
        }
        for (&xv, w) in xs.remainder().iter().zip(rows) {
            for (yv, &a) in y.iter_mut().zip(w) {
                *yv = fmadd::<FMA>(xv, a, *yv);
            }
        }
    }
}

multiversion! {
    /// `y = elu(y)` elementwise.
    pub(crate) fn elu_inplace<FMA>(y: &mut [f32]) {
        for v in y.iter_mut() {
            *v = elu(*v);
        }
    }
}

multiversion! {
    /// One Adam update over matching slices (PyTorch's formula):
    /// `m = b1 m + (1-b1) g`, `v = b2 v + (1-b2) g²`, `p -= step_size m / (sqrt(v)/sqrt_bc2 + eps)`
    /// where `step_size = lr / (1 - b1^t)` and `sqrt_bc2 = sqrt(1 - b2^t)`.
    pub(crate) fn adam_update<FMA>(
        p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32],
        b1: f32, b2: f32, step_size: f32, sqrt_bc2: f32, eps: f32,
    ) {
        let (c1, c2) = (1.0 - b1, 1.0 - b2);
        for (((pv, &gv), mv), vv) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
            let mn = b1 * *mv + c1 * gv;
            let vn = b2 * *vv + c2 * (gv * gv);
            *mv = mn;
            *vv = vn;
            *pv -= step_size * (mn / (vn.sqrt() / sqrt_bc2 + eps));
        }
    }
}

multiversion! {
    /// Sum of squares accumulated in f64 (8 lanes, fixed order).
    pub(crate) fn sum_sq<FMA>(g: &[f32]) -> f64 {
        let mut acc = [0f64; 8];
        let mut it = g.chunks_exact(8);
        for c in &mut it {
            for i in 0..8 {
                let x = c[i] as f64;
                acc[i] += x * x;
            }
        }
        let mut s = ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
        for &x in it.remainder() {
            s += (x as f64) * (x as f64);
        }
        s
    }
}

multiversion! {
    /// `g *= c`.
    pub(crate) fn scale<FMA>(g: &mut [f32], c: f32) {
        for v in g.iter_mut() {
            *v *= c;
        }
    }
}

multiversion! {
    /// `dst += src`.
    pub(crate) fn add_assign<FMA>(dst: &mut [f32], src: &[f32]) {
        for (d, &s) in dst.iter_mut().zip(src) {
            *d += s;
        }
    }
}

multiversion! {
    /// Row-wise `x = clamp((x - mean) * inv_std, -clip, clip)`; `x` `[rows, n]`.
    pub(crate) fn normalize_rows<FMA>(x: &mut [f32], mean: &[f32], inv_std: &[f32], clip: f32) {
        let n = mean.len();
        for row in x.chunks_exact_mut(n) {
            for ((v, &m), &s) in row.iter_mut().zip(mean).zip(inv_std) {
                let y = (*v - m) * s;
                let y = select(y > clip, clip, y);
                *v = select(y < -clip, -clip, y);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// gemm wrappers. All matrices are row-major with the documented shapes; the wrappers
// check slice lengths, so the raw-pointer calls below stay in bounds.
// ---------------------------------------------------------------------------------------

/// `y[rows, out] = x[rows, in] · Wᵀ` with `W` `[out, in]` (overwrites `y`).
pub(crate) fn mm_xwt(y: &mut [f32], x: &[f32], w: &[f32], rows: usize, n_in: usize, n_out: usize) {
    assert!(y.len() >= rows * n_out && x.len() >= rows * n_in && w.len() >= n_out * n_in);
    if rows == 0 || n_out == 0 {
        return;
    }
    if n_in == 0 {
        y[..rows * n_out].fill(0.0);
        return;
    }
    // SAFETY: lengths checked above cover every element addressed by the strides
    // (dst: rows×out row-major; lhs: rows×in row-major; rhs: element (k=i, n=o) at
    // w[o*in + i]). `y` is a unique borrow, so it aliases neither input.
    unsafe {
        gemm::gemm(
            rows,
            n_out,
            n_in,
            y.as_mut_ptr(),
            1,
            n_out as isize,
            false,
            x.as_ptr(),
            1,
            n_in as isize,
            w.as_ptr(),
            n_in as isize,
            1,
            0.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        )
    }
}

/// `dW[out, in] += gᵀ · x` with `g` `[rows, out]`, `x` `[rows, in]`.
pub(crate) fn mm_acc_gtx(
    dw: &mut [f32],
    g: &[f32],
    x: &[f32],
    rows: usize,
    n_in: usize,
    n_out: usize,
) {
    assert!(dw.len() >= n_out * n_in && g.len() >= rows * n_out && x.len() >= rows * n_in);
    if rows == 0 || n_out == 0 || n_in == 0 {
        return;
    }
    // SAFETY: lengths checked above; lhs element (m=o, k=r) at g[r*out + o], rhs element
    // (k=r, n=i) at x[r*in + i], dst element (o, i) at dw[o*in + i]. `dw` is unique.
    unsafe {
        gemm::gemm(
            n_out,
            n_in,
            rows,
            dw.as_mut_ptr(),
            1,
            n_in as isize,
            true,
            g.as_ptr(),
            n_out as isize,
            1,
            x.as_ptr(),
            1,
            n_in as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        )
    }
}

/// `dx[rows, in] = g[rows, out] · W` with `W` `[out, in]` (overwrites `dx`).
pub(crate) fn mm_gw(dx: &mut [f32], g: &[f32], w: &[f32], rows: usize, n_in: usize, n_out: usize) {
    mm_gw_cols(dx, g, w, rows, n_in, n_out, 0, n_in);
}

/// `dx[rows, nc] = g[rows, out] · W[:, c0..c0+nc]` with `W` `[out, in]` (overwrites `dx`):
/// the input gradient of the columns `c0..c0+nc` only.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mm_gw_cols(
    dx: &mut [f32],
    g: &[f32],
    w: &[f32],
    rows: usize,
    n_in: usize,
    n_out: usize,
    c0: usize,
    nc: usize,
) {
    assert!(
        dx.len() >= rows * nc
            && g.len() >= rows * n_out
            && w.len() >= n_out * n_in
            && c0 + nc <= n_in
    );
    if rows == 0 || nc == 0 {
        return;
    }
    if n_out == 0 {
        dx[..rows * nc].fill(0.0);
        return;
    }
    // SAFETY: lengths checked above; lhs g row-major [rows, out], rhs element (k=o, n=i) at
    // w[o*in + c0 + i] (c0 + i < in, o < out, so inside W), dst row-major [rows, nc].
    // `dx` is unique.
    unsafe {
        gemm::gemm(
            rows,
            nc,
            n_out,
            dx.as_mut_ptr(),
            1,
            nc as isize,
            false,
            g.as_ptr(),
            1,
            n_out as isize,
            w.as_ptr().add(c0),
            1,
            n_in as isize,
            0.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filled(n: usize, seed: u32) -> Vec<f32> {
        // Small integers and halves: every product and partial sum below is exact in f32.
        (0..n as u32)
            .map(|i| {
                ((i.wrapping_mul(2_654_435_761).wrapping_add(seed) >> 7) % 9) as f32 * 0.5 - 2.0
            })
            .collect()
    }

    #[test]
    fn small_batch_product_matches_the_hand_count_and_gemm() {
        // 2 × 3 by W 2 × 3: [1 2 3; 4 5 6] · [1 0 -1; 2 1 0]ᵀ = [-2 4; -2 13].
        let mut y = [0f32; 4];
        mm_xwt_small(
            &mut y,
            &[1., 2., 3., 4., 5., 6.],
            &[1., 0., -1., 2., 1., 0.],
            2,
            3,
            2,
        );
        assert_eq!(y, [-2., 4., -2., 13.]);
        // Every block/edge combination (rows and outputs around multiples of 4, inputs around
        // multiples of 16): with exact values the two kernels agree to the bit.
        for rows in [1, 3, 4, 5, 8, 9] {
            for n_in in [1, 15, 16, 17, 33, 64] {
                for n_out in [1, 4, 6, 9] {
                    let (x, w) = (filled(rows * n_in, 1), filled(n_out * n_in, 2));
                    let (mut a, mut b) = (vec![0f32; rows * n_out], vec![1f32; rows * n_out]);
                    mm_xwt(&mut a, &x, &w, rows, n_in, n_out);
                    mm_xwt_small(&mut b, &x, &w, rows, n_in, n_out);
                    assert_eq!(a, b, "rows {rows} in {n_in} out {n_out}");
                }
            }
        }
    }

    #[test]
    fn a_row_of_the_small_batch_product_does_not_depend_on_the_batch() {
        // Inexact values: each row of a 7-row product equals, bit for bit, the same row computed
        // alone (an edge row) and in a 4-row block; and it is within float error of gemm's.
        let (n_in, n_out) = (1381, 13);
        let mut rng = crate::Rng::new(3);
        let (mut x, mut w) = (vec![0f32; 7 * n_in], vec![0f32; n_out * n_in]);
        rng.fill_normal(&mut x);
        rng.fill_normal(&mut w);
        let mut all = vec![0f32; 7 * n_out];
        mm_xwt_small(&mut all, &x, &w, 7, n_in, n_out);
        for r in 0..7 {
            let mut one = vec![0f32; n_out];
            mm_xwt_small(&mut one, &x[r * n_in..(r + 1) * n_in], &w, 1, n_in, n_out);
            let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&one),
                bits(&all[r * n_out..(r + 1) * n_out]),
                "row {r}"
            );
        }
        let mut g = vec![0f32; 7 * n_out];
        mm_xwt(&mut g, &x, &w, 7, n_in, n_out);
        for (a, b) in all.iter().zip(&g) {
            assert!((a - b).abs() <= 1e-4 * (1.0 + b.abs()), "{a} vs gemm {b}");
        }
    }

    #[test]
    fn expm1_matches_libm() {
        let mut worst = 0f64;
        let mut x = -90.0f32;
        while x <= 0.0 {
            let got = expm1_neg(x) as f64;
            let want = (x as f64).exp_m1();
            let err = (got - want).abs() / want.abs().max(1e-30);
            if want.abs() > 1e-30 {
                worst = worst.max(err);
            }
            x += 0.000_731;
        }
        assert!(worst < 4e-7, "worst relative error {worst}");
        assert_eq!(expm1_neg(0.0), 0.0);
        assert_eq!(elu(2.5), 2.5);
    }

    #[test]
    fn kernel_levels_agree() {
        let mut rng = crate::Rng::new(3);
        let (rows, n_in, n_out) = (3, 37, 13);
        let mut w = vec![0.0; n_in * n_out];
        let mut x = vec![0.0; n_in];
        let mut b = vec![0.0; n_out];
        rng.fill_uniform(&mut w, -1.0, 1.0);
        rng.fill_uniform(&mut x, -1.0, 1.0);
        rng.fill_uniform(&mut b, -1.0, 1.0);
        let mut y_ref = vec![0.0; n_out];
        let mut wt = vec![0.0; n_in * n_out];
        for o in 0..n_out {
            y_ref[o] = (0..n_in)
                .map(|i| w[o * n_in + i] as f64 * x[i] as f64)
                .sum::<f64>() as f32
                + b[o];
            for i in 0..n_in {
                wt[i * n_out + o] = w[o * n_in + i];
            }
        }
        let mut g = vec![0.0; rows * n_out];
        rng.fill_uniform(&mut g, -3.0, 3.0);
        let mut results = Vec::new();
        for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Baseline] {
            cap_simd_level(level);
            let mut y = vec![0.0; n_out];
            matvec_t_bias(&wt, &x, &b, &mut y);
            for (a, r) in y.iter().zip(&y_ref) {
                assert!((a - r).abs() < 1e-5, "{level:?}: {a} vs {r}");
            }
            let mut e = g.clone();
            bias_elu(&mut e, &b);
            let mut db = vec![0.0; n_out];
            let mut gg = g.clone();
            elu_backward(&mut gg, &e, &mut db);
            results.push((e, gg, db, sum_sq(&g)));
        }
        cap_simd_level(SimdLevel::Avx512);
        assert_eq!(results[0], results[1]);
        assert_eq!(results[0], results[2]);
    }
}
