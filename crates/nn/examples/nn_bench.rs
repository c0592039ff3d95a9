//! `cargo run -p haic-nn --release --example nn_bench [-- BATCH THREADS ITERS]`
//! `cargo run -p haic-nn --release --example nn_bench -- --products`
//!
//! Times PPO-shaped actor+critic updates (400→[512,256,256]→23, 600→[512,256,128]→1)
//! and batch-1 actor latency; with `--products`, the first layer's forward product on
//! `default`'s 1381-wide input by the small-batch kernel and by `gemm` at batch sizes 8–512.

fn main() {
    if std::env::args().nth(1).as_deref() == Some("--products") {
        println!("rows | small-batch kernel GFLOP/s | gemm GFLOP/s   (1381 → 512, one thread, medians of 9 rounds)");
        for rows in [8, 16, 32, 64, 96, 128, 192, 256, 512] {
            let (s, g) = haic_nn::bench_layer_product(rows, 1381, 512, (4096 / rows).max(8), 9);
            println!("{rows:4} | {s:6.1} | {g:6.1}");
        }
        return;
    }
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numeric argument"))
        .collect();
    let batch = args.first().copied().unwrap_or(16384);
    let threads = args.get(1).copied().unwrap_or(2);
    let iters = args.get(2).copied().unwrap_or(5);
    println!("simd level: {:?}", haic_nn::simd_level());
    println!("{}", haic_nn::bench_update(400, 600, batch, threads, iters));
    println!("{}", haic_nn::bench_actor_latency(400, 20_000));
}
