//! `cargo run -p haic-learn --release --example learn_bench -- [batch] [threads]`: `haic bench learn`'s numbers.

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let batch = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(16384);
    let threads = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let r = haic_learn::bench_learn(&haic_learn::LearnBenchConfig {
        batch,
        threads,
        ..Default::default()
    });
    println!("{r}");
}
