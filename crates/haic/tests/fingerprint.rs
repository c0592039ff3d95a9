//! The behaviour fingerprint: a fixed-seed pipeline (teacher → stage 1 → stage 2, each
//! evaluated) hashed into one number per step, compared with the numbers recorded below.
//!
//! It guards refactors that must not change any result (issue 27: code moved between files and
//! crates, hand-written pieces replaced by crates): training logs (every non-timing column of
//! every row: losses, KL, rewards, terminations, in-training evaluations) and the table-protocol
//! evaluation of each stage's final policy (success, lengths, returns, every metric, the
//! world-model errors) must stay bit for bit what they were.
//!
//! The numbers depend on the floating-point path: `haic-nn`'s kernels and `gemm` choose their
//! instructions at run time (AVX-512 where the CPU has it: `haic_nn::simd_level`). They were
//! recorded on an AVX2 machine (the 2-core AMD EPYC VM this project is developed on). On a CPU
//! whose level has no recorded numbers the test runs the pipeline twice and asserts the two runs
//! agree (a seed fixes a run), and prints the numbers to record.
//!
//! When a change is *meant* to change results, record the new numbers it prints, and say why in
//! the commit.

use std::path::Path;
use std::process::Command;

/// What each recorded number covers, in order.
const PARTS: [&str; 6] = [
    "teacher",
    "stage 1",
    "stage 2",
    "export + sim2sim",
    "onnx bytes",
    "push_cart teacher",
];

/// Recorded fingerprints `(simd level, one per PARTS)`.
const RECORDED: &[(&str, [u64; 6])] = &[(
    "Avx2",
    [
        0xa03d3a0d30054b33,
        0x369280ae663363ea,
        0xe71f47d48ff46e78,
        0xa6b8ea138381731b,
        0x65fa1aabbdfe54c7, // re-recorded: the contract as mjlab-style metadata_props (issue 28)
        0xdb60e6c1476b0932,
    ],
)];

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

struct Fnv(u64);

impl Fnv {
    fn text(&mut self, s: &str) {
        for b in s.bytes().chain([0xff]) {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn run(args: &[&str]) -> Vec<u8> {
    let o = haic().args(args).output().expect("haic runs");
    assert!(
        o.status.success(),
        "haic {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout
}

fn fnv_bytes(bytes: &[u8]) -> u64 {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for &b in bytes {
        h.0 ^= b as u64;
        h.0 = h.0.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h.0
}

/// A JSON value without its `checkpoint` fields (paths of this run's temporary folder).
fn without_paths(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("checkpoint");
            m.values_mut().for_each(without_paths);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(without_paths),
        _ => {}
    }
}

/// Every non-timing field of `log.csv` and the behaviour fields of a `--json` evaluation of the
/// run's latest checkpoint (64-bit FNV-1a over their text).
fn stage_fingerprint(dir: &Path) -> u64 {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    for l in lines {
        for (f, name) in l.split(',').zip(&head) {
            if !haic_learn::runners::TIMING_COLUMNS.contains(name) {
                h.text(name);
                h.text(f);
            }
        }
    }
    let o = haic()
        .args([
            "eval",
            "--episodes",
            "3",
            "--seed",
            "5",
            "--json",
            "--checkpoint",
        ])
        .arg(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "success_rate",
        "mean_episode_length",
        "mean_return",
        "metrics",
        "endings",
        "per_episode",
        "world_model",
        "world_model_objects",
    ] {
        // serde_json prints a map's keys in a fixed order and floats by the shortest
        // representation that reads back to the same bits.
        h.text(key);
        h.text(&v.get(key).map(|x| x.to_string()).unwrap_or_default());
    }
    h.0
}

/// The pipeline once, in `root`: a privileged-encoder teacher on `default` (4 envs, 4
/// iterations, evaluations on the way), stage 1 from it (3 iterations: `--iterations` counts
/// from the teacher's start) and stage 2 from that (2 iterations), all on one thread with seed
/// 11; then stage 2's student exported (the runtime artifact, its contract JSON and reference
/// tables; the ONNX apart) and run through the deploy stack by `haic sim2sim` (2 episodes of
/// 60 steps). And a paper task with a rolling object, grip feedforward and posed object points:
/// a push_cart teacher (2 iterations) where the authors' clips are present (`../shared/data`
/// or `HAIC_DATA`; else 0).
fn pipeline(root: &Path) -> [u64; 6] {
    let _ = std::fs::remove_dir_all(root);
    let (t, s1, s2) = (
        root.join("teacher"),
        root.join("stage1"),
        root.join("stage2"),
    );
    let p = |d: &Path| d.to_str().unwrap().to_string();
    let common = [
        "--task",
        "default",
        "--envs",
        "4",
        "--threads",
        "1",
        "--mini-batches",
        "2",
        "--seed",
        "11",
        "--eval-every",
        "2",
        "--eval-episodes",
        "2",
    ];
    let mut a = vec![
        "train",
        "--stage",
        "teacher",
        "--priv-encoder",
        "on",
        "--iterations",
        "4",
    ];
    a.extend(common);
    let tp = p(&t);
    a.extend(["--out", &tp]);
    run(&a);
    let mut a = vec![
        "train",
        "--stage",
        "distill",
        "--iterations",
        "7",
        "--teacher",
        &tp,
    ];
    a.extend(common);
    let s1p = p(&s1);
    a.extend(["--out", &s1p]);
    run(&a);
    let mut a = vec![
        "train",
        "--stage",
        "finetune",
        "--iterations",
        "9",
        "--from",
        &s1p,
    ];
    a.extend(common);
    let s2p = p(&s2);
    a.extend(["--out", &s2p]);
    run(&a);
    let e = root.join("export");
    run(&[
        "export",
        "--checkpoint",
        &s2p,
        "--out",
        &p(&e.join("student.onnx")),
    ]);
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for f in [
        "student.haic",
        "student.json",
        "student.reference.npy",
        "student.reference_static.npy",
    ] {
        h.text(f);
        h.text(&format!(
            "{:016x}",
            fnv_bytes(&std::fs::read(e.join(f)).unwrap())
        ));
    }
    let out = run(&[
        "sim2sim",
        "--policy",
        &p(&e.join("student.haic")),
        "--task",
        "default",
        "--episodes",
        "2",
        "--max-steps",
        "60",
        "--json",
    ]);
    let mut v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    without_paths(&mut v);
    // The bridge's physics step is a setting echoed into the JSON, not a result: checked at its
    // default here and left out of the hash (the hash predates the key).
    let dt = v.as_object_mut().unwrap().remove("bridge_physics_dt_s");
    assert_eq!(dt, Some(serde_json::json!(0.000_25)));
    h.text(&v.to_string());
    let onnx = fnv_bytes(&std::fs::read(e.join("student.onnx")).unwrap());
    let cart = if haic_env::spec::default_data_root()
        .join("haic-motions")
        .is_dir()
    {
        let c = root.join("push_cart");
        let mut a = vec![
            "train",
            "--task",
            "push_cart",
            "--grip-ff",
            "10",
            "--priv-encoder",
            "on",
            "--iterations",
            "2",
            "--out",
        ];
        let cp = p(&c);
        a.push(&cp);
        a.extend(&common[2..]);
        run(&a);
        stage_fingerprint(&c)
    } else {
        0
    };
    let f = [
        stage_fingerprint(&t),
        stage_fingerprint(&s1),
        stage_fingerprint(&s2),
        h.0,
        onnx,
        cart,
    ];
    std::fs::remove_dir_all(root).ok();
    f
}

#[test]
fn a_fixed_seed_pipeline_gives_the_recorded_fingerprint() {
    let root = std::env::temp_dir().join(format!("haic_fingerprint_{}", std::process::id()));
    let got = pipeline(&root);
    let level = format!("{:?}", haic_nn::simd_level());
    println!("fingerprint on {level}: {got:#018x?}");
    match RECORDED.iter().find(|(l, _)| *l == level) {
        Some((_, want)) => {
            for (i, name) in PARTS.iter().enumerate() {
                if got[i] == 0 {
                    println!("{name}: not run (no clip data)");
                    continue;
                }
                assert_eq!(
                    got[i], want[i],
                    "{name}: fingerprint {:#018x}, recorded {:#018x} on {level}: a result changed (the whole set now: {got:#018x?})",
                    got[i], want[i]
                );
            }
        }
        None => {
            let again = pipeline(&root);
            assert_eq!(got, again, "two runs of one seed differ on {level}");
        }
    }
}
