//! Benchmarks of the HAIC network shapes (used by `haic bench learn`). Timing targets
//! belong here and in the `bench` example, never in unit tests.

use std::time::Instant;

use crate::adam::{clip_grad_norm, Adam};
use crate::gaussian::Gaussian;
use crate::kernels::{simd_level, SimdLevel};
use crate::linear::Activation;
use crate::mlp::{FrozenMlp, Mlp, Tape};
use crate::rng::Rng;

/// Actor hidden widths.
pub const ACTOR_HIDDEN: [usize; 3] = [512, 256, 256];
/// Actor output (G1 action dimension).
pub const ACTOR_OUT: usize = 23;
/// Critic hidden widths.
pub const CRITIC_HIDDEN: [usize; 3] = [512, 256, 128];

/// Result of [`bench_update`]. Times are seconds per update, medians over `iters` (robust
/// to other processes on a shared machine).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Minibatch size.
    pub batch: usize,
    /// Threads used.
    pub threads: usize,
    /// Timed updates.
    pub iters: usize,
    /// Actor parameters (incl. log-std).
    pub actor_params: usize,
    /// Critic parameters.
    pub critic_params: usize,
    /// Median wall time of one full update.
    pub secs_per_update: f64,
    /// Fastest update.
    pub best_secs_per_update: f64,
    /// `batch / secs_per_update` (median-based).
    pub samples_per_sec: f64,
    /// Actor + critic forward (median).
    pub forward_secs: f64,
    /// Loss gradients + actor + critic backward (median).
    pub backward_secs: f64,
    /// Grad clipping + Adam (median).
    pub optimizer_secs: f64,
    /// Vector level of this crate's kernels (gemm dispatches on its own).
    pub simd: SimdLevel,
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "batch {} threads {} ({:?}): {:.0} samples/s (best {:.0}), median {:.1} ms/update (forward {:.1}, backward {:.1}, optimizer {:.1} ms)",
            self.batch,
            self.threads,
            self.simd,
            self.samples_per_sec,
            self.batch as f64 / self.best_secs_per_update,
            self.secs_per_update * 1e3,
            self.forward_secs * 1e3,
            self.backward_secs * 1e3,
            self.optimizer_secs * 1e3
        )
    }
}

/// Times PPO-shaped updates on random data: actor `actor_in→[512,256,256]→23` (ELU) with a
/// Gaussian head, critic `critic_in→[512,256,128]→1`, each update = both forwards,
/// log-prob/entropy/value-loss gradients, both backwards (no input gradients), global
/// grad-norm clipping (1.0) and one Adam step. One untimed warm-up update precedes
/// `iters` timed ones (`iters` >= 1 recommended; 0 times the warm-up alone).
///
/// # Panics
/// If `actor_in`, `critic_in` or `batch` is 0.
pub fn bench_update(
    actor_in: usize,
    critic_in: usize,
    batch: usize,
    threads: usize,
    iters: usize,
) -> BenchReport {
    let mut rng = Rng::new(0x5eed);
    let sizes = |i: usize, h: &[usize], o: usize| [&[i][..], h, &[o][..]].concat();
    let mut actor = Mlp::new(
        &sizes(actor_in, &ACTOR_HIDDEN, ACTOR_OUT),
        Activation::Elu,
        Activation::Identity,
        &mut rng,
    )
    .expect("valid actor sizes");
    let mut critic = Mlp::new(
        &sizes(critic_in, &CRITIC_HIDDEN, 1),
        Activation::Elu,
        Activation::Identity,
        &mut rng,
    )
    .expect("valid critic sizes");
    let mut head = Gaussian::new(ACTOR_OUT, 1.0);
    let mut adam = Adam::for_groups(&[&actor.params, &head.log_std, &critic.params], 1e-4);
    let (mut ta, mut tc) = (Tape::new(threads), Tape::new(threads));

    let mut obs = vec![0.0; batch * actor_in];
    let mut cobs = vec![0.0; batch * critic_in];
    let mut actions = vec![0.0; batch * ACTOR_OUT];
    let mut adv = vec![0.0; batch];
    let mut ret = vec![0.0; batch];
    rng.fill_normal(&mut obs);
    rng.fill_normal(&mut cobs);
    rng.fill_normal(&mut actions);
    rng.fill_normal(&mut adv);
    rng.fill_normal(&mut ret);
    let mut logp = vec![0.0; batch];
    let mut old_logp = vec![0.0; batch];
    let mut dlogp = vec![0.0; batch];
    let mut dmean = vec![0.0; batch * ACTOR_OUT];
    let mut dv = vec![0.0; batch];

    let (mut tf, mut tb, mut to) = (Vec::new(), Vec::new(), Vec::new());
    for it in 0..=iters {
        let t0 = Instant::now();
        actor.params.zero_grad();
        critic.params.zero_grad();
        head.log_std.zero_grad();
        let mean = actor.forward(&mut ta, &obs, batch);
        let value = critic.forward(&mut tc, &cobs, batch);
        let t1 = Instant::now();
        head.log_prob(mean, &actions, &mut logp);
        if it == 0 {
            old_logp.copy_from_slice(&logp);
        }
        let inv_b = 1.0 / batch as f32;
        for (((d, &a), &lp), &lo) in dlogp.iter_mut().zip(&adv).zip(&logp).zip(&old_logp) {
            // d/dlogp of the surrogate -A·exp(logp - logp_old) / batch
            *d = -a * inv_b * (lp - lo).exp();
        }
        head.log_prob_backward(mean, &actions, &dlogp, &mut dmean);
        head.entropy_backward(-0.01);
        for ((d, &v), &r) in dv.iter_mut().zip(value).zip(&ret) {
            *d = 2.0 * (v - r) * inv_b;
        }
        actor.backward(&mut ta, &dmean, None);
        critic.backward(&mut tc, &dv, None);
        let t2 = Instant::now();
        clip_grad_norm(
            &mut [&mut actor.params, &mut head.log_std, &mut critic.params],
            1.0,
        );
        adam.step(&mut [&mut actor.params, &mut head.log_std, &mut critic.params]);
        let t3 = Instant::now();
        tf.push((t1 - t0).as_secs_f64());
        tb.push((t2 - t1).as_secs_f64());
        to.push((t3 - t2).as_secs_f64());
    }
    // drop the warm-up update unless it is the only one
    if iters > 0 {
        tf.remove(0);
        tb.remove(0);
        to.remove(0);
    }
    let total: Vec<f64> = (0..tf.len()).map(|i| tf[i] + tb[i] + to[i]).collect();
    let best = total.iter().copied().fold(f64::INFINITY, f64::min);
    let per = median(total);
    BenchReport {
        batch,
        threads,
        iters,
        actor_params: actor.num_params() + head.act_dim(),
        critic_params: critic.num_params(),
        secs_per_update: per,
        best_secs_per_update: best,
        samples_per_sec: batch as f64 / per,
        forward_secs: median(tf),
        backward_secs: median(tb),
        optimizer_secs: median(to),
        simd: simd_level(),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Result of [`bench_actor_latency`], microseconds per batch-1 forward.
#[derive(Clone, Debug, PartialEq)]
pub struct LatencyReport {
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Mean.
    pub mean_us: f64,
    /// Timed calls.
    pub iters: usize,
}

impl std::fmt::Display for LatencyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "batch-1 actor forward: p50 {:.2} µs, p99 {:.2} µs, mean {:.2} µs ({} calls)",
            self.p50_us, self.p99_us, self.mean_us, self.iters
        )
    }
}

/// Times single-sample forwards of the actor `actor_in→[512,256,256]→23` through
/// [`FrozenMlp::forward_one`] (one thread, transposed-weight matrix-vector kernel), each
/// call timed separately after 100 warm-up calls. Weights stay cache-hot in this loop.
///
/// # Panics
/// If `actor_in` is 0.
pub fn bench_actor_latency(actor_in: usize, iters: usize) -> LatencyReport {
    let mut rng = Rng::new(7);
    let sizes = [&[actor_in][..], &ACTOR_HIDDEN, &[ACTOR_OUT]].concat();
    let actor = Mlp::new(&sizes, Activation::Elu, Activation::Identity, &mut rng)
        .expect("valid actor sizes");
    let mut frozen = FrozenMlp::new(&actor);
    let mut obs = vec![0.0; actor_in];
    rng.fill_normal(&mut obs);
    let mut sink = 0.0f32;
    for _ in 0..100 {
        sink += frozen.forward_one(&obs)[0];
    }
    let mut times = Vec::with_capacity(iters);
    for i in 0..iters {
        obs[i % actor_in] += 1e-3;
        let t = Instant::now();
        let out = frozen.forward_one(&obs);
        sink += out[0];
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    std::hint::black_box(sink);
    if times.is_empty() {
        return LatencyReport {
            p50_us: 0.0,
            p99_us: 0.0,
            mean_us: 0.0,
            iters,
        };
    }
    let mean_us = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(|a, b| a.total_cmp(b));
    let pct = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    LatencyReport {
        p50_us: pct(0.50),
        p99_us: pct(0.99),
        mean_us,
        iters,
    }
}

/// Matrix-product rate this machine reaches with the layers' own `gemm` calls: `threads`
/// threads at once, each multiplying two 1024 × 1024 matrices (`mm_xwt`, the forward's
/// product) for about `seconds`; the sum of the threads' rates, GFLOP/s (2 FLOP per
/// multiply-add). The roofline that `haic bench train` holds the learner's rate against.
pub fn gemm_peak_gflop_per_s(threads: usize, seconds: f64) -> f64 {
    const N: usize = 1024;
    let one = || {
        let (x, w) = (vec![0.5f32; N * N], vec![0.25f32; N * N]);
        let mut y = vec![0f32; N * N];
        crate::kernels::mm_xwt(&mut y, &x, &w, N, N, N); // warm-up
        let (t0, mut reps) = (Instant::now(), 0u64);
        while reps == 0 || t0.elapsed().as_secs_f64() < seconds {
            crate::kernels::mm_xwt(&mut y, &x, &w, N, N, N);
            reps += 1;
        }
        std::hint::black_box(&y);
        2.0 * (N * N * N) as f64 * reps as f64 / t0.elapsed().as_secs_f64() / 1e9
    };
    std::thread::scope(|s| {
        let hs: Vec<_> = (0..threads.max(1)).map(|_| s.spawn(one)).collect();
        hs.into_iter()
            .map(|h| h.join().expect("gemm thread panicked"))
            .sum()
    })
}

/// One layer's forward product `[rows, n_in] · [n_out, n_in]ᵀ` by the small-batch kernel and by
/// `gemm`, one thread, interleaved rounds: the median GFLOP/s of each over `reps` calls per round
/// and `rounds` rounds. How [`crate::kernels`]'s `SMALL_BATCH_ROWS` was chosen (`nn_bench`
/// example, `--products`).
pub fn bench_layer_product(
    rows: usize,
    n_in: usize,
    n_out: usize,
    reps: usize,
    rounds: usize,
) -> (f64, f64) {
    let mut rng = Rng::new(7);
    let (mut x, mut w) = (vec![0f32; rows * n_in], vec![0f32; n_out * n_in]);
    rng.fill_normal(&mut x);
    rng.fill_normal(&mut w);
    let mut y = vec![0f32; rows * n_out];
    let flop = 2.0 * (rows * n_in * n_out) as f64 * reps.max(1) as f64;
    let (mut small, mut big) = (Vec::new(), Vec::new());
    for _ in 0..rounds.max(1) {
        let t = Instant::now();
        for _ in 0..reps.max(1) {
            crate::kernels::mm_xwt_small(&mut y, &x, &w, rows, n_in, n_out);
        }
        small.push(flop / t.elapsed().as_secs_f64() / 1e9);
        let t = Instant::now();
        for _ in 0..reps.max(1) {
            crate::kernels::mm_xwt(&mut y, &x, &w, rows, n_in, n_out);
        }
        big.push(flop / t.elapsed().as_secs_f64() / 1e9);
        std::hint::black_box(&y);
    }
    (median(small), median(big))
}
