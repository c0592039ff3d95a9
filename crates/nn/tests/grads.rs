//! Finite-difference checks of every hand-derived backward pass.
#![allow(clippy::needless_range_loop)]

use haic_nn::{elu, elu_grad_from_output, Activation, FrozenMlp, Gaussian, Mlp, Rng, Tape};

/// Central-difference step (f32 network, f64 loss accumulation).
const H: f32 = 3e-3;

fn close(fd: f64, an: f64, what: &str) {
    let tol = 1e-3 + 1e-2 * an.abs().max(fd.abs());
    assert!(
        (fd - an).abs() <= tol,
        "{what}: finite difference {fd} vs analytic {an}"
    );
}

/// L = Σ c ⊙ net(x), accumulated in f64.
fn loss(net: &Mlp, tape: &mut Tape, x: &[f32], batch: usize, c: &[f32]) -> f64 {
    net.forward(tape, x, batch)
        .iter()
        .zip(c)
        .map(|(&y, &c)| y as f64 * c as f64)
        .sum()
}

/// Checks dL/dθ for every parameter and dL/dx for every input of `net`.
fn check_mlp(
    sizes: &[usize],
    hidden: Activation,
    output: Activation,
    batch: usize,
    threads: usize,
    seed: u64,
) {
    let mut rng = Rng::new(seed);
    let mut net = Mlp::new(sizes, hidden, output, &mut rng).unwrap();
    // move biases away from the Kaiming range so some units sit on each side of the ELU
    let mut x = vec![0.0; batch * net.in_dim()];
    rng.fill_uniform(&mut x, -2.0, 2.0);
    let mut c = vec![0.0; batch * net.out_dim()];
    rng.fill_uniform(&mut c, -1.0, 1.0);
    let mut tape = Tape::new(threads);
    tape.set_chunk_rows(7); // exercise multi-chunk paths
    net.forward(&mut tape, &x, batch);
    net.params.zero_grad();
    let mut dx = vec![f32::NAN; x.len()];
    net.backward(&mut tape, &c, Some(&mut dx));
    let grads = net.params.grads.clone();

    for i in 0..net.num_params() {
        let orig = net.params.values[i];
        net.params.values[i] = orig + H;
        let lp = loss(&net, &mut tape, &x, batch, &c);
        net.params.values[i] = orig - H;
        let lm = loss(&net, &mut tape, &x, batch, &c);
        net.params.values[i] = orig;
        close(
            (lp - lm) / (2.0 * H as f64),
            grads[i] as f64,
            &format!("{sizes:?} param {i}"),
        );
    }
    for i in 0..x.len() {
        let orig = x[i];
        x[i] = orig + H;
        let lp = loss(&net, &mut tape, &x, batch, &c);
        x[i] = orig - H;
        let lm = loss(&net, &mut tape, &x, batch, &c);
        x[i] = orig;
        close(
            (lp - lm) / (2.0 * H as f64),
            dx[i] as f64,
            &format!("{sizes:?} input {i}"),
        );
    }
}

#[test]
fn elu_and_its_derivative() {
    for k in -400..=400 {
        let x = k as f32 * 0.0173 + 0.001;
        let want = if x > 0.0 {
            x as f64
        } else {
            (x as f64).exp_m1()
        };
        assert!(
            (elu(x) as f64 - want).abs() <= 1e-7 * want.abs().max(1e-3),
            "elu({x})"
        );
        let h = 1e-3f64;
        let f = |v: f64| if v > 0.0 { v } else { v.exp_m1() };
        let fd = (f(x as f64 + h) - f(x as f64 - h)) / (2.0 * h);
        if (x as f64).abs() > h {
            close(
                fd,
                elu_grad_from_output(elu(x)) as f64,
                &format!("elu'({x})"),
            );
        }
    }
    assert_eq!(Activation::Elu.apply(-1e9), -1.0);
    assert_eq!(Activation::Identity.grad_from_output(-3.0), 1.0);
}

#[test]
fn linear_identity_backward() {
    check_mlp(&[5, 4], Activation::Identity, Activation::Identity, 3, 1, 1);
    check_mlp(&[5, 4], Activation::Identity, Activation::Identity, 9, 1, 2);
}

#[test]
fn linear_elu_backward() {
    check_mlp(&[5, 4], Activation::Elu, Activation::Elu, 3, 1, 3);
    check_mlp(&[5, 4], Activation::Elu, Activation::Elu, 11, 1, 4);
}

#[test]
fn mlp_param_and_input_grads() {
    check_mlp(
        &[6, 8, 7, 3],
        Activation::Elu,
        Activation::Identity,
        5,
        1,
        5,
    );
    check_mlp(
        &[6, 8, 7, 3],
        Activation::Elu,
        Activation::Identity,
        20,
        1,
        6,
    );
    check_mlp(&[3, 9, 1], Activation::Elu, Activation::Elu, 13, 1, 7);
}

#[test]
fn mlp_threaded_matches_single_thread() {
    let (batch, sizes) = (700, [13, 32, 17, 5]);
    let mut rng = Rng::new(11);
    let net0 = Mlp::new(&sizes, Activation::Elu, Activation::Identity, &mut rng).unwrap();
    let mut x = vec![0.0; batch * sizes[0]];
    rng.fill_normal(&mut x);
    let mut c = vec![0.0; batch * 5];
    rng.fill_normal(&mut c);
    let run = |threads: usize, chunk: usize| {
        let mut net = net0.clone();
        let mut tape = Tape::new(threads);
        tape.set_chunk_rows(chunk);
        let y = net.forward(&mut tape, &x, batch).to_vec();
        let mut dx = vec![0.0; x.len()];
        net.backward(&mut tape, &c, Some(&mut dx));
        (y, net.params.grads, dx)
    };
    let (y1, g1, dx1) = run(1, 1000);
    for (threads, chunk) in [(2, 64), (3, 100), (5, 7)] {
        let (y, g, dx) = run(threads, chunk);
        let diff = |a: &[f32], b: &[f32]| {
            a.iter()
                .zip(b)
                .map(|(p, q)| (p - q).abs() / (1.0 + q.abs()))
                .fold(0.0f32, f32::max)
        };
        assert!(
            diff(&y, &y1) < 1e-5,
            "outputs differ with {threads} threads"
        );
        assert!(
            diff(&dx, &dx1) < 1e-5,
            "input grads differ with {threads} threads"
        );
        assert!(
            diff(&g, &g1) < 1e-4,
            "param grads differ with {threads} threads"
        );
    }
}

#[test]
fn frozen_mlp_matches_batched_forward() {
    let mut rng = Rng::new(12);
    let mut net = Mlp::new(
        &[37, 64, 29, 23],
        Activation::Elu,
        Activation::Identity,
        &mut rng,
    )
    .unwrap();
    let batch = 40;
    let mut x = vec![0.0; batch * 37];
    rng.fill_normal(&mut x);
    let mut tape = Tape::new(1);
    let mut frozen = FrozenMlp::new(&net);
    let check = |net: &Mlp, tape: &mut Tape, frozen: &mut FrozenMlp| {
        let big = net.forward(tape, &x, batch).to_vec();
        for r in [0, 17, 39] {
            let one = net.forward(tape, &x[r * 37..(r + 1) * 37], 1).to_vec();
            let fr = frozen.forward_one(&x[r * 37..(r + 1) * 37]).to_vec();
            for ((a, f), b) in one.iter().zip(&fr).zip(&big[r * 23..(r + 1) * 23]) {
                assert!(
                    (a - b).abs() < 1e-5 * (1.0 + b.abs()),
                    "row {r}: batch-1 {a} vs batched {b}"
                );
                assert!(
                    (f - b).abs() < 1e-5 * (1.0 + b.abs()),
                    "row {r}: frozen {f} vs batched {b}"
                );
            }
        }
    };
    check(&net, &mut tape, &mut frozen);
    net.params.values.iter_mut().for_each(|v| *v *= -1.1);
    frozen.update(&net);
    check(&net, &mut tape, &mut frozen);
    // odd layer count (output lands in the other ping-pong buffer)
    let net2 = Mlp::new(&[5, 7, 3], Activation::Elu, Activation::Elu, &mut rng).unwrap();
    let mut f2 = FrozenMlp::new(&net2);
    let want = net2.forward(&mut tape, &x[..5], 1).to_vec();
    let got = f2.forward_one(&x[..5]);
    assert!(
        want.iter().zip(got).all(|(a, b)| (a - b).abs() < 1e-6),
        "{want:?} vs {got:?}"
    );
}

#[test]
fn grads_accumulate_across_backward_calls() {
    let mut rng = Rng::new(13);
    let mut net = Mlp::new(&[4, 6, 2], Activation::Elu, Activation::Identity, &mut rng).unwrap();
    let x: Vec<f32> = (0..24).map(|i| (i as f32 * 0.37).sin()).collect();
    let c: Vec<f32> = (0..12).map(|i| (i as f32 * 0.91).cos()).collect();
    let mut tape = Tape::new(1);
    net.forward(&mut tape, &x, 6);
    net.params.zero_grad();
    net.backward(&mut tape, &c, None);
    let once = net.params.grads.clone();
    net.forward(&mut tape, &x, 6);
    net.backward(&mut tape, &c, None);
    for (a, b) in net.params.grads.iter().zip(&once) {
        assert!((a - 2.0 * b).abs() <= 1e-6 * (1.0 + b.abs()));
    }
}

/// Gaussian log-prob: L = Σ_b w_b log p(a_b | μ_b) (+ k · entropy); FD wrt μ and log σ.
#[test]
fn gaussian_log_prob_and_entropy_grads() {
    let (batch, act) = (4, 3);
    let mut rng = Rng::new(21);
    let mut head = Gaussian::new(act, 1.0);
    head.log_std.values.copy_from_slice(&[-0.3, 0.2, 0.5]);
    let mut mean = vec![0.0; batch * act];
    rng.fill_normal(&mut mean);
    let mut actions = vec![0.0; batch * act];
    rng.fill_normal(&mut actions);
    let w: Vec<f32> = (0..batch).map(|b| 0.5 + b as f32 * 0.3).collect();
    let k_ent = 0.7f32;

    let total = |head: &Gaussian, mean: &[f32]| -> f64 {
        let mut lp = vec![0.0; batch];
        head.log_prob(mean, &actions, &mut lp);
        lp.iter()
            .zip(&w)
            .map(|(&l, &w)| l as f64 * w as f64)
            .sum::<f64>()
            + k_ent as f64 * head.entropy() as f64
    };

    // values against the textbook formulas
    let mut lp = vec![0.0; batch];
    head.log_prob(&mean, &actions, &mut lp);
    for b in 0..batch {
        let want: f64 = (0..act)
            .map(|j| {
                let s = (head.log_std.values[j] as f64).exp();
                let d = (actions[b * act + j] - mean[b * act + j]) as f64;
                -d * d / (2.0 * s * s) - s.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln()
            })
            .sum();
        assert!(
            (lp[b] as f64 - want).abs() < 1e-5,
            "log_prob[{b}] {} vs {want}",
            lp[b]
        );
    }
    let want_h: f64 = head
        .log_std
        .values
        .iter()
        .map(|&l| 0.5 + 0.5 * (2.0 * std::f64::consts::PI).ln() + l as f64)
        .sum();
    assert!((head.entropy() as f64 - want_h).abs() < 1e-6);

    head.log_std.zero_grad();
    let mut dmean = vec![f32::NAN; batch * act];
    head.log_prob_backward(&mean, &actions, &w, &mut dmean);
    head.entropy_backward(k_ent);
    let dls = head.log_std.grads.clone();

    for i in 0..mean.len() {
        let mut m = mean.clone();
        m[i] += H;
        let lp = total(&head, &m);
        m[i] -= 2.0 * H;
        let lm = total(&head, &m);
        close(
            (lp - lm) / (2.0 * H as f64),
            dmean[i] as f64,
            &format!("dmean[{i}]"),
        );
    }
    for j in 0..act {
        let mut h = head.clone();
        h.log_std.values[j] += H;
        let lp = total(&h, &mean);
        h.log_std.values[j] -= 2.0 * H;
        let lm = total(&h, &mean);
        close(
            (lp - lm) / (2.0 * H as f64),
            dls[j] as f64,
            &format!("dlog_std[{j}]"),
        );
    }
}

#[test]
fn gaussian_sampling_statistics() {
    let head = Gaussian::new(2, 0.5);
    let n = 40_000;
    let mean: Vec<f32> = (0..n).flat_map(|_| [1.0, -2.0]).collect();
    let mut out = vec![0.0; 2 * n];
    head.sample(&mean, &mut Rng::new(5), &mut out);
    for j in 0..2 {
        let xs: Vec<f64> = out.iter().skip(j).step_by(2).map(|&v| v as f64).collect();
        let mu = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n as f64;
        assert!((mu - mean[j] as f64).abs() < 0.01, "mean {mu}");
        assert!((var.sqrt() - 0.5).abs() < 0.01, "std {}", var.sqrt());
    }
    assert!((head.std()[0] - 0.5).abs() < 1e-7);
}

/// `Mlp::backward_input_cols` gives the chosen columns of the full input gradient (checked
/// against finite differences too) and the same parameter gradients, single- and multi-threaded.
#[test]
fn partial_input_gradient_is_the_chosen_columns_of_the_full_one() {
    let sizes = [11, 16, 9, 4];
    let mut rng = Rng::new(21);
    let net0 = Mlp::new(&sizes, Activation::Elu, Activation::Identity, &mut rng).unwrap();
    for (batch, threads, chunk) in [(6usize, 1usize, 4usize), (300, 2, 64)] {
        let mut x = vec![0.0; batch * 11];
        rng.fill_uniform(&mut x, -2.0, 2.0);
        let mut c = vec![0.0; batch * 4];
        rng.fill_uniform(&mut c, -1.0, 1.0);
        let mut net = net0.clone();
        let mut tape = Tape::new(threads);
        tape.set_chunk_rows(chunk);
        net.forward(&mut tape, &x, batch);
        let mut full = vec![0.0; x.len()];
        net.backward(&mut tape, &c, Some(&mut full));
        let g_full = std::mem::take(&mut net.params.grads);
        net.params.grads = vec![0.0; g_full.len()];
        let cols = 7..11;
        let mut part = vec![f32::NAN; batch * cols.len()];
        net.forward(&mut tape, &x, batch);
        net.backward_input_cols(&mut tape, &c, cols.clone(), &mut part);
        for (a, b) in net.params.grads.iter().zip(&g_full) {
            assert!(
                (a - b).abs() <= 1e-6 * (1.0 + b.abs()),
                "param grad {a} vs {b}"
            );
        }
        for r in 0..batch {
            for (k, col) in cols.clone().enumerate() {
                let (p, f) = (part[r * cols.len() + k], full[r * 11 + col]);
                assert!(
                    (p - f).abs() <= 1e-6 * (1.0 + f.abs()),
                    "row {r} col {col}: {p} vs {f}"
                );
            }
        }
        if batch > 10 {
            continue;
        }
        for r in 0..batch {
            for (k, col) in cols.clone().enumerate() {
                let i = r * 11 + col;
                let orig = x[i];
                x[i] = orig + H;
                let lp = loss(&net, &mut tape, &x, batch, &c);
                x[i] = orig - H;
                let lm = loss(&net, &mut tape, &x, batch, &c);
                x[i] = orig;
                close(
                    (lp - lm) / (2.0 * H as f64),
                    part[r * cols.len() + k] as f64,
                    &format!("input {i}"),
                );
            }
        }
    }
}
