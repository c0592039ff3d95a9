//! `cargo run -p haic-nn --release --example nn_bench [-- BATCH THREADS ITERS]`
//!
//! Times PPO-shaped actor+critic updates (400→[512,256,256]→23, 600→[512,256,128]→1)
//! and batch-1 actor latency.

fn main() {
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
