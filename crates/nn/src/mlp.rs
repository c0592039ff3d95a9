//! Multi-layer perceptrons and the reusable activation tape.

use crate::error::{NnError, Result};
use crate::io::Checkpoint;
use crate::kernels;
use crate::linear::{Activation, Linear};
use crate::params::Params;
use crate::rng::Rng;

/// A stack of [`Linear`] layers with all parameters in one flat [`Params`] buffer.
///
/// Built from a size list `[in, h1, ..., out]`: hidden layers use the hidden activation,
/// the last layer the output activation. Flat layout: layer 0's `W` `[h1, in]` row-major,
/// layer 0's `b` `[h1]`, layer 1's `W`, ... (exactly PyTorch's `parameters()` order for an
/// `nn.Sequential` of `nn.Linear`s).
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    layers: Vec<Linear>,
    /// All weights and biases, and their gradient accumulators.
    pub params: Params,
}

impl Mlp {
    /// A new MLP with PyTorch-default init (Kaiming-uniform a=√5 ⇒ weights and biases
    /// `U(±1/√in)`), drawn layer by layer from `rng`: same seed ⇒ same bits.
    ///
    /// # Errors
    /// [`NnError::InvalidConfig`] if `sizes` has fewer than 2 entries or contains a 0.
    pub fn new(
        sizes: &[usize],
        hidden: Activation,
        output: Activation,
        rng: &mut Rng,
    ) -> Result<Self> {
        let mut mlp = Self::zeros(sizes, hidden, output)?;
        for layer in &mlp.layers {
            layer.init_kaiming_uniform(&mut mlp.params.values, rng);
        }
        Ok(mlp)
    }

    /// A new MLP with all parameters zero.
    ///
    /// # Errors
    /// As [`Mlp::new`].
    pub fn zeros(sizes: &[usize], hidden: Activation, output: Activation) -> Result<Self> {
        let acts: Vec<Activation> = (1..sizes.len())
            .map(|l| if l + 1 == sizes.len() { output } else { hidden })
            .collect();
        Self::with_activations(sizes, &acts)
    }

    fn with_activations(sizes: &[usize], acts: &[Activation]) -> Result<Self> {
        if sizes.len() < 2 || sizes.contains(&0) {
            return Err(NnError::InvalidConfig(format!(
                "MLP sizes must list >= 2 positive widths [in, ..., out], got {sizes:?}"
            )));
        }
        if acts.len() != sizes.len() - 1 {
            return Err(NnError::InvalidConfig(format!(
                "{} activations for {} layers",
                acts.len(),
                sizes.len() - 1
            )));
        }
        let mut offset = 0;
        let layers = sizes
            .windows(2)
            .zip(acts)
            .map(|(w, &activation)| {
                let l = Linear {
                    in_dim: w[0],
                    out_dim: w[1],
                    activation,
                    offset,
                };
                offset += l.num_params();
                l
            })
            .collect();
        Ok(Mlp {
            layers,
            params: Params::zeros(offset),
        })
    }

    /// The layers, input to output.
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }

    /// `[in, h1, ..., out]`.
    pub fn sizes(&self) -> Vec<usize> {
        std::iter::once(self.in_dim())
            .chain(self.layers.iter().map(|l| l.out_dim))
            .collect()
    }

    /// Input features.
    pub fn in_dim(&self) -> usize {
        self.layers[0].in_dim
    }

    /// Output features.
    pub fn out_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].out_dim
    }

    /// Floating-point operations of the matrix products of a forward pass over `rows` rows:
    /// `2 · rows · Σ in·out` over the layers (bias, activation and elementwise work not
    /// counted).
    pub fn forward_flop(&self, rows: usize) -> f64 {
        self.layers
            .iter()
            .map(|l| 2.0 * (rows * l.in_dim * l.out_dim) as f64)
            .sum()
    }

    /// Floating-point operations of the matrix products of a backward pass over `rows` rows
    /// that computes the input gradient of `input_cols` of the input's columns (0: none, as
    /// [`Mlp::backward`] with `dx = None`): every layer's weight gradient, the inner layers'
    /// input gradients and the first layer's for those columns.
    pub fn backward_flop(&self, rows: usize, input_cols: usize) -> f64 {
        let r = rows as f64;
        self.layers
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let dx_cols = if i == 0 { input_cols } else { l.in_dim };
                2.0 * r * (l.in_dim * l.out_dim + dx_cols * l.out_dim) as f64
            })
            .sum()
    }

    /// Number of scalar parameters.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }

    /// Forward pass for `batch` samples `x` `[batch, in]` row-major; returns the output
    /// `[batch, out]` (a view into `tape`) and keeps every layer's activations in `tape`
    /// for [`Mlp::backward`]. Once the tape has seen this batch size its buffers are reused
    /// (see [`Tape`]). Rows are split across `tape.threads()` threads when the batch has at
    /// least [`MIN_ROWS_PER_THREAD`] rows per thread. For single samples at low latency use
    /// [`FrozenMlp`] (this path goes through `gemm`'s matrix-vector code, about 2× slower).
    ///
    /// # Panics
    /// If `x.len() != batch * in_dim`.
    pub fn forward<'t>(&self, tape: &'t mut Tape, x: &[f32], batch: usize) -> &'t [f32] {
        assert_eq!(
            x.len(),
            batch * self.in_dim(),
            "Mlp::forward: x must be [batch={batch}, in={}]",
            self.in_dim()
        );
        tape.prepare(self, batch);
        tape.input.copy_from_slice(x);
        let threads = tape.threads_for(batch);
        let chunk = tape.chunk_rows;
        let params = &self.params.values[..];
        let layers = &self.layers[..];
        if threads == 1 {
            forward_rows(layers, params, &tape.input, &mut tape.acts, batch, chunk);
        } else {
            let bounds = row_bounds(batch, threads);
            let mut per_thread: Vec<Vec<&mut [f32]>> = (0..threads)
                .map(|_| Vec::with_capacity(layers.len()))
                .collect();
            for (buf, layer) in tape.acts.iter_mut().zip(layers) {
                let mut rest: &mut [f32] = buf;
                for (t, views) in per_thread.iter_mut().enumerate() {
                    let (a, b) = std::mem::take(&mut rest)
                        .split_at_mut((bounds[t + 1] - bounds[t]) * layer.out_dim);
                    views.push(a);
                    rest = b;
                }
            }
            let n_in = self.in_dim();
            let input = &tape.input[..];
            std::thread::scope(|s| {
                let mut it = per_thread.into_iter().enumerate();
                let (_, mut first) = it.next().expect("threads >= 1");
                for (t, mut views) in it {
                    let (r0, r1) = (bounds[t], bounds[t + 1]);
                    let x_t = &input[r0 * n_in..r1 * n_in];
                    s.spawn(move || forward_rows(layers, params, x_t, &mut views, r1 - r0, chunk));
                }
                forward_rows(
                    layers,
                    params,
                    &input[..bounds[1] * n_in],
                    &mut first,
                    bounds[1],
                    chunk,
                );
            });
        }
        tape.forwarded = true;
        tape.output()
    }

    /// Backward pass for the batch last run through `tape` by [`Mlp::forward`].
    ///
    /// `dout` `[batch, out]` is dL/d(output). Parameter gradients are **added** to
    /// `self.params.grads`; if `dx` `[batch, in]` is given it is **overwritten** with
    /// dL/d(input) (skipped otherwise, saving the first layer's input-gradient product).
    ///
    /// # Panics
    /// If `tape` holds no forward pass of an MLP with this shape, or slice lengths differ.
    pub fn backward(&mut self, tape: &mut Tape, dout: &[f32], dx: Option<&mut [f32]>) {
        let n_in = self.in_dim();
        self.backward_impl(tape, dout, dx, 0..n_in);
    }

    /// As [`Mlp::backward`], but the input gradient is computed for the input columns `cols`
    /// only: `dx` `[batch, cols.len()]` is **overwritten** with dL/d`x[:, cols]`. Parameter
    /// gradients are **added** as in [`Mlp::backward`]. The first layer's input-gradient
    /// product then costs `cols.len()/in` of the full one (a composite network that feeds part
    /// of its input from an upstream module needs the gradient of that part alone).
    ///
    /// # Panics
    /// As [`Mlp::backward`], or if `cols` is empty or reaches past `in`.
    pub fn backward_input_cols(
        &mut self,
        tape: &mut Tape,
        dout: &[f32],
        cols: std::ops::Range<usize>,
        dx: &mut [f32],
    ) {
        assert!(
            cols.start < cols.end && cols.end <= self.in_dim(),
            "Mlp::backward_input_cols: columns {cols:?} outside the input [0, {})",
            self.in_dim()
        );
        self.backward_impl(tape, dout, Some(dx), cols);
    }

    fn backward_impl(
        &mut self,
        tape: &mut Tape,
        dout: &[f32],
        mut dx: Option<&mut [f32]>,
        cols: std::ops::Range<usize>,
    ) {
        assert!(
            tape.forwarded && tape.matches(self),
            "Mlp::backward: tape holds no forward pass of this MLP"
        );
        let batch = tape.batch;
        assert_eq!(
            dout.len(),
            batch * self.out_dim(),
            "Mlp::backward: dout must be [batch={batch}, out={}]",
            self.out_dim()
        );
        let n_dx = cols.len();
        if let Some(dx) = dx.as_deref() {
            assert_eq!(
                dx.len(),
                batch * n_dx,
                "Mlp::backward: dx must be [batch={batch}, {n_dx} input columns]"
            );
        }
        let threads = tape.threads_for(batch);
        tape.prepare_workers(self, threads, batch.div_ceil(threads));
        let chunk = tape.chunk_rows;
        let layers = &self.layers[..];
        let params = &self.params.values[..];
        let (input, acts) = (&tape.input[..], &tape.acts[..]);
        if threads == 1 {
            let w = &mut tape.workers[0];
            let ctx = BackCtx {
                layers,
                params,
                input,
                acts,
                dout,
                cols: (cols.start, cols.end),
            };
            ctx.run(&mut self.params.grads, &mut w.g, dx, 0, batch, chunk);
        } else {
            let bounds = row_bounds(batch, threads);
            let grads = &mut self.params.grads[..];
            let mut dx_parts: Vec<Option<&mut [f32]>> = Vec::with_capacity(threads);
            let mut rest = dx.take();
            for t in 0..threads {
                match rest.take() {
                    Some(d) => {
                        let (a, b) = d.split_at_mut((bounds[t + 1] - bounds[t]) * n_dx);
                        dx_parts.push(Some(a));
                        rest = Some(b);
                    }
                    None => dx_parts.push(None),
                }
            }
            let workers = &mut tape.workers[..threads];
            std::thread::scope(|s| {
                let ctx = BackCtx {
                    layers,
                    params,
                    input,
                    acts,
                    dout,
                    cols: (cols.start, cols.end),
                };
                let mut it = workers.iter_mut().zip(dx_parts).enumerate();
                let (_, (w0, dx0)) = it.next().expect("threads >= 1");
                for (t, (w, dxt)) in it {
                    let (r0, r1) = (bounds[t], bounds[t + 1]);
                    s.spawn(move || {
                        w.pgrad.fill(0.0);
                        ctx.run(&mut w.pgrad, &mut w.g, dxt, r0, r1, chunk);
                    });
                }
                ctx.run(grads, &mut w0.g, dx0, 0, bounds[1], chunk);
            });
            for w in &tape.workers[1..threads] {
                kernels::add_assign(&mut self.params.grads, &w.pgrad);
            }
        }
    }

    /// Writes `{prefix}.sizes` (u64), `{prefix}.activations` (u64: 0 identity, 1 ELU) and
    /// per layer `{prefix}.{l}.weight` `[out, in]` and `{prefix}.{l}.bias` `[out]` (f32).
    ///
    /// # Errors
    /// [`NnError::DuplicateTensor`] if the names are already in `ckpt`.
    pub fn save(&self, ckpt: &mut Checkpoint, prefix: &str) -> Result<()> {
        let sizes: Vec<u64> = self.sizes().iter().map(|&s| s as u64).collect();
        ckpt.put_u64(&format!("{prefix}.sizes"), &[sizes.len()], &sizes)?;
        let acts: Vec<u64> = self.layers.iter().map(|l| l.activation.code()).collect();
        ckpt.put_u64(&format!("{prefix}.activations"), &[acts.len()], &acts)?;
        for (i, l) in self.layers.iter().enumerate() {
            let v = &self.params.values;
            ckpt.put_f32(
                &format!("{prefix}.{i}.weight"),
                &[l.out_dim, l.in_dim],
                l.weight(v),
            )?;
            ckpt.put_f32(&format!("{prefix}.{i}.bias"), &[l.out_dim], l.bias(v))?;
        }
        Ok(())
    }

    /// Loads weights saved by [`Mlp::save`] into this MLP, checking that sizes and
    /// activations match. Gradients are zeroed.
    ///
    /// # Errors
    /// Missing tensors, dtype or shape mismatches (naming the tensor and both shapes).
    pub fn load(&mut self, ckpt: &Checkpoint, prefix: &str) -> Result<()> {
        let other = Self::from_checkpoint(ckpt, prefix)?;
        let (mine, theirs) = (self.sizes(), other.sizes());
        if mine != theirs {
            return Err(NnError::ShapeMismatch {
                name: format!("{prefix}.sizes"),
                expected: mine,
                found: theirs,
            });
        }
        for (a, b) in self.layers.iter().zip(&other.layers) {
            if a.activation != b.activation {
                return Err(NnError::InvalidConfig(format!(
                    "`{prefix}.activations`: checkpoint has {:?}, network has {:?}",
                    b.activation, a.activation
                )));
            }
        }
        self.params = other.params;
        Ok(())
    }

    /// Builds a new MLP (sizes, activations, weights) from a checkpoint written by [`Mlp::save`].
    ///
    /// # Errors
    /// As [`Mlp::load`], plus invalid stored sizes or activation codes.
    pub fn from_checkpoint(ckpt: &Checkpoint, prefix: &str) -> Result<Self> {
        let sizes_name = format!("{prefix}.sizes");
        let n = ckpt
            .shape_of(&sizes_name)
            .ok_or_else(|| NnError::MissingTensor(sizes_name.clone()))?
            .iter()
            .product();
        let sizes: Vec<usize> = ckpt
            .get_u64(&sizes_name, &[n])?
            .iter()
            .map(|&s| s as usize)
            .collect();
        let acts_name = format!("{prefix}.activations");
        let acts = ckpt
            .get_u64(&acts_name, &[n.saturating_sub(1)])?
            .iter()
            .map(|&c| {
                Activation::from_code(c).ok_or_else(|| {
                    NnError::Malformed(format!("`{acts_name}`: unknown activation code {c}"))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut mlp = Self::with_activations(&sizes, &acts)?;
        for (i, l) in mlp.layers.clone().iter().enumerate() {
            let w = ckpt.get_f32(&format!("{prefix}.{i}.weight"), &[l.out_dim, l.in_dim])?;
            let b = ckpt.get_f32(&format!("{prefix}.{i}.bias"), &[l.out_dim])?;
            let (dw, db) = l.weight_bias_mut(&mut mlp.params.values);
            dw.copy_from_slice(w);
            db.copy_from_slice(b);
        }
        Ok(mlp)
    }
}

/// Splits `batch` rows into `threads` contiguous ranges: thread `t` gets `b[t]..b[t+1]`.
fn row_bounds(batch: usize, threads: usize) -> Vec<usize> {
    (0..=threads).map(|t| batch * t / threads).collect()
}

/// Forward for `rows` rows: `input` `[rows, in]`, `acts[l]` the rows' part of layer `l`'s output.
fn forward_rows<A: AsMut<[f32]> + AsRef<[f32]>>(
    layers: &[Linear],
    params: &[f32],
    input: &[f32],
    acts: &mut [A],
    rows: usize,
    chunk: usize,
) {
    let mut r0 = 0;
    while r0 < rows {
        let r1 = (r0 + chunk).min(rows);
        for (l, layer) in layers.iter().enumerate() {
            let (prev, cur) = acts.split_at_mut(l);
            let (ni, no) = (layer.in_dim, layer.out_dim);
            let x = if l == 0 {
                &input[r0 * ni..r1 * ni]
            } else {
                &prev[l - 1].as_ref()[r0 * ni..r1 * ni]
            };
            layer.forward(params, x, &mut cur[0].as_mut()[r0 * no..r1 * no], r1 - r0);
        }
        r0 = r1;
    }
}

/// Shared, read-only inputs of one backward pass.
#[derive(Clone, Copy)]
struct BackCtx<'a> {
    layers: &'a [Linear],
    params: &'a [f32],
    input: &'a [f32],
    acts: &'a [Vec<f32>],
    dout: &'a [f32],
    /// Input columns `[start, end)` whose gradient `dx` holds (all for [`Mlp::backward`]).
    cols: (usize, usize),
}

impl BackCtx<'_> {
    /// Backward over rows `r_begin..r_end` in chunks; `g` are chunk-sized per-layer scratch
    /// buffers, `pgrad` the flat gradient buffer to add into, `dx` the rows' part of dL/dx.
    fn run(
        &self,
        pgrad: &mut [f32],
        g: &mut [Vec<f32>],
        mut dx: Option<&mut [f32]>,
        r_begin: usize,
        r_end: usize,
        chunk: usize,
    ) {
        let nl = self.layers.len();
        let out_dim = self.layers[nl - 1].out_dim;
        let mut r0 = r_begin;
        while r0 < r_end {
            let r1 = (r0 + chunk).min(r_end);
            let n = r1 - r0;
            g[nl - 1][..n * out_dim].copy_from_slice(&self.dout[r0 * out_dim..r1 * out_dim]);
            for l in (0..nl).rev() {
                let layer = &self.layers[l];
                let (ni, no) = (layer.in_dim, layer.out_dim);
                let (lower, upper) = g.split_at_mut(l);
                let x = if l == 0 {
                    &self.input[r0 * ni..r1 * ni]
                } else {
                    &self.acts[l - 1][r0 * ni..r1 * ni]
                };
                let y = &self.acts[l][r0 * no..r1 * no];
                if l > 0 {
                    let dxl = Some(&mut lower[l - 1][..n * ni]);
                    layer.backward(self.params, pgrad, x, y, &mut upper[0], dxl, n);
                    continue;
                }
                let nc = self.cols.1 - self.cols.0;
                let dx0 = dx
                    .as_deref_mut()
                    .map(|d| &mut d[(r0 - r_begin) * nc..(r1 - r_begin) * nc]);
                if nc == ni {
                    layer.backward(self.params, pgrad, x, y, &mut upper[0], dx0, n);
                } else {
                    // `upper[0]` holds dL/dz after the parameter backward: dx = dz · W[:, cols].
                    layer.backward(self.params, pgrad, x, y, &mut upper[0], None, n);
                    if let Some(d) = dx0 {
                        kernels::mm_gw_cols(
                            d,
                            &upper[0],
                            layer.weight(self.params),
                            n,
                            ni,
                            no,
                            self.cols.0,
                            nc,
                        );
                    }
                }
            }
            r0 = r1;
        }
    }
}

/// Per-thread backward scratch.
#[derive(Clone, Debug, Default)]
struct Worker {
    /// Per layer `[chunk, out_l]`: dL/d(output of layer l) for the current chunk.
    g: Vec<Vec<f32>>,
    /// Private flat gradient accumulator (unused by thread 0, which adds straight into
    /// the MLP's gradients).
    pgrad: Vec<f32>,
}

/// Reusable forward/backward workspace for one [`Mlp`]: the batch's input copy and every
/// layer's output (`[batch, out_l]` row-major), plus per-thread backward scratch.
///
/// Buffers grow on first use with a given batch size and are reused afterwards, so
/// steady-state calls allocate none of the activation/gradient storage (the multi-threaded
/// path allocates a few per-thread slice handles, and `gemm` allocates small packing
/// buffers per product). Use one tape per network whose backward is pending.
#[derive(Clone, Debug)]
pub struct Tape {
    threads: usize,
    chunk_rows: usize,
    batch: usize,
    sizes: Vec<usize>,
    forwarded: bool,
    input: Vec<f32>,
    acts: Vec<Vec<f32>>,
    workers: Vec<Worker>,
}

/// Below this many rows per thread a batch is not split across threads.
pub const MIN_ROWS_PER_THREAD: usize = 128;

impl Default for Tape {
    fn default() -> Self {
        Self::new(1)
    }
}

impl Tape {
    /// A tape that splits large batches over `threads` OS threads (clamped to >= 1).
    pub fn new(threads: usize) -> Self {
        Tape {
            threads: threads.max(1),
            chunk_rows: 4096,
            batch: 0,
            sizes: Vec::new(),
            forwarded: false,
            input: Vec::new(),
            acts: Vec::new(),
            workers: Vec::new(),
        }
    }

    /// Number of threads used for large batches.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Sets the number of threads used for large batches (clamped to >= 1).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// Rows one thread pushes through all layers at a time (default 4096). Backward scratch
    /// is `chunk_rows × width` per layer and thread. Measured on a 2-core Zen 4: 4096–8192
    /// beats 128–1024 (`gemm` blocks for cache itself; longer row blocks amortise packing
    /// and the weight-gradient read-modify-write).
    pub fn chunk_rows(&self) -> usize {
        self.chunk_rows
    }

    /// Sets [`Tape::chunk_rows`] (clamped to >= 1).
    pub fn set_chunk_rows(&mut self, rows: usize) {
        self.chunk_rows = rows.max(1);
        self.workers.clear();
    }

    /// Batch size of the last forward pass.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// Output `[batch, out]` of the last forward pass (empty before any).
    pub fn output(&self) -> &[f32] {
        self.acts.last().map_or(&[], |v| &v[..])
    }

    /// Output of layer `l` `[batch, out_l]` from the last forward pass.
    pub fn layer_output(&self, l: usize) -> &[f32] {
        &self.acts[l]
    }

    fn threads_for(&self, batch: usize) -> usize {
        self.threads.min(batch / MIN_ROWS_PER_THREAD).max(1)
    }

    /// Whether the buffers are laid out for `mlp`'s sizes (no allocation).
    fn matches(&self, mlp: &Mlp) -> bool {
        self.sizes.len() == mlp.layers.len() + 1
            && self.sizes[0] == mlp.in_dim()
            && self.sizes[1..]
                .iter()
                .zip(&mlp.layers)
                .all(|(&s, l)| s == l.out_dim)
    }

    fn prepare(&mut self, mlp: &Mlp, batch: usize) {
        if !self.matches(mlp) {
            self.sizes = mlp.sizes();
            self.acts = vec![Vec::new(); mlp.layers.len()];
            self.workers.clear();
        }
        self.batch = batch;
        self.forwarded = false;
        self.input.resize(batch * mlp.in_dim(), 0.0);
        for (a, l) in self.acts.iter_mut().zip(&mlp.layers) {
            a.resize(batch * l.out_dim, 0.0);
        }
    }

    /// Ensures `threads` workers whose scratch holds `min(chunk_rows, rows)` rows (grows only).
    fn prepare_workers(&mut self, mlp: &Mlp, threads: usize, rows: usize) {
        let rows = self.chunk_rows.min(rows);
        while self.workers.len() < threads {
            self.workers.push(Worker::default());
        }
        for (t, w) in self.workers.iter_mut().take(threads).enumerate() {
            if w.g.len() != mlp.layers.len() {
                w.g = vec![Vec::new(); mlp.layers.len()];
            }
            for (g, l) in w.g.iter_mut().zip(&mlp.layers) {
                if g.len() < rows * l.out_dim {
                    g.resize(rows * l.out_dim, 0.0);
                }
            }
            if t > 0 && w.pgrad.len() != mlp.num_params() {
                w.pgrad = vec![0.0; mlp.num_params()];
            }
        }
    }
}

/// Read-only snapshot of an [`Mlp`] for low-latency single-sample inference (deployment,
/// batch-1 rollouts). Weights are stored transposed, `[in, out]` row-major per layer, so the
/// matrix-vector product vectorises along the outputs; two ping-pong buffers make
/// [`FrozenMlp::forward_one`] allocation-free. Results equal [`Mlp::forward`] up to f32
/// rounding (summation order differs). Refresh with [`FrozenMlp::update`] after training steps.
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenMlp {
    layers: Vec<Linear>,
    /// Per layer: transposed weight `[in, out]`.
    wt: Vec<Vec<f32>>,
    /// Per layer: bias `[out]`.
    bias: Vec<Vec<f32>>,
    bufs: [Vec<f32>; 2],
}

impl FrozenMlp {
    /// Snapshot of `mlp`'s current weights.
    pub fn new(mlp: &Mlp) -> Self {
        let width = mlp.layers.iter().map(|l| l.out_dim).max().unwrap_or(0);
        let mut f = FrozenMlp {
            layers: mlp.layers.clone(),
            wt: mlp
                .layers
                .iter()
                .map(|l| vec![0.0; l.in_dim * l.out_dim])
                .collect(),
            bias: mlp.layers.iter().map(|l| vec![0.0; l.out_dim]).collect(),
            bufs: [vec![0.0; width], vec![0.0; width]],
        };
        f.update(mlp);
        f
    }

    /// Re-copies the weights of `mlp` (no allocation).
    ///
    /// # Panics
    /// If `mlp`'s layer shapes differ from the snapshot's.
    pub fn update(&mut self, mlp: &Mlp) {
        assert!(
            self.layers.len() == mlp.layers.len()
                && self.layers.iter().zip(&mlp.layers).all(|(a, b)| (
                    a.in_dim,
                    a.out_dim,
                    a.activation
                ) == (
                    b.in_dim,
                    b.out_dim,
                    b.activation
                )),
            "FrozenMlp::update: MLP shape differs from the snapshot"
        );
        for ((l, wt), b) in mlp.layers.iter().zip(&mut self.wt).zip(&mut self.bias) {
            let w = l.weight(&mlp.params.values);
            for o in 0..l.out_dim {
                for i in 0..l.in_dim {
                    wt[i * l.out_dim + o] = w[o * l.in_dim + i];
                }
            }
            b.copy_from_slice(l.bias(&mlp.params.values));
        }
    }

    /// Input features.
    pub fn in_dim(&self) -> usize {
        self.layers[0].in_dim
    }

    /// Output features.
    pub fn out_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].out_dim
    }

    /// Forward of one sample `x` `[in]`; returns the output `[out]` (an internal buffer).
    ///
    /// # Panics
    /// If `x.len() != in_dim`.
    pub fn forward_one(&mut self, x: &[f32]) -> &[f32] {
        assert_eq!(
            x.len(),
            self.in_dim(),
            "FrozenMlp::forward_one: x must be [in={}]",
            self.in_dim()
        );
        let [a, b] = &mut self.bufs;
        for (l, layer) in self.layers.iter().enumerate() {
            let (src, dst): (&[f32], &mut [f32]) = match l {
                0 => (x, &mut a[..layer.out_dim]),
                _ if l % 2 == 1 => (&a[..layer.in_dim], &mut b[..layer.out_dim]),
                _ => (&b[..layer.in_dim], &mut a[..layer.out_dim]),
            };
            kernels::matvec_t_bias(&self.wt[l], src, &self.bias[l], dst);
            if layer.activation == Activation::Elu {
                kernels::elu_inplace(dst);
            }
        }
        let n = self.layers.len();
        let out = if n % 2 == 1 {
            &self.bufs[0]
        } else {
            &self.bufs[1]
        };
        &out[..self.out_dim()]
    }
}
