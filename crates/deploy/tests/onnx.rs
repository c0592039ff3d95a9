//! The exported ONNX model, run by tract-onnx, computes what haic-nn computes (normalizer with
//! clip, ELU MLP; a privileged encoder in front of the actor) within 1e-5; `policy.json`
//! describes it.

mod fixture;

use haic_deploy::onnx::{
    encoded_mlp_onnx_bytes, export_onnx, policy_onnx_bytes, INPUT_NAME, OPSET, OUTPUT_NAME,
    PRIV_FEATURE_NAME,
};
use haic_deploy::PolicyArtifact;
use haic_nn::{Activation, FrozenMlp, Mlp, Rng, RunningNorm};
use tract_onnx::prelude::*;

fn check(a: &PolicyArtifact, trials: usize, seed: u64) -> f32 {
    let bytes = policy_onnx_bytes(a);
    let model = tract_onnx::onnx()
        .model_for_read(&mut &bytes[..])
        .expect("tract reads the model")
        .into_optimized()
        .expect("optimizes")
        .into_runnable()
        .expect("runnable");
    let dim = a.policy_dim();
    let mut net = FrozenMlp::new(&a.actor);
    let mut rng = Rng::new(seed);
    let mut worst = 0f32;
    for _ in 0..trials {
        // Raw observations around the normalizer's statistics, some far out (exercises the clip).
        let x: Vec<f32> = (0..dim).map(|_| rng.uniform_range(-8.0, 8.0)).collect();
        let t = Tensor::from_shape(&[1, dim], &x).unwrap();
        let out = model.run(tvec!(t.into_tvalue())).expect("runs");
        let y: Vec<f32> = out[0]
            .to_plain_array_view::<f32>()
            .unwrap()
            .iter()
            .copied()
            .collect();
        assert_eq!(out[0].shape(), &[1, 23]);
        let mut xn = x.clone();
        if let Some(n) = &a.norm {
            n.normalize(&mut xn);
        }
        let want = net.forward_one(&xn);
        for (i, (p, q)) in y.iter().zip(want).enumerate() {
            let d = (p - q).abs();
            assert!(d <= 1e-5, "output {i}: onnx {p} vs haic-nn {q}");
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn onnx_matches_haic_nn_with_the_normalizer() {
    let a = fixture::artifact(&[64, 32, 32]);
    assert!(a.contract.normalizer.as_ref().unwrap().clip.is_some());
    let w = check(&a, 20, 1);
    eprintln!("worst |onnx − haic-nn| = {w:e}");
}

#[test]
fn onnx_matches_haic_nn_at_full_size_and_without_a_normalizer() {
    let t = fixture::task();
    let dim: usize = t.policy_terms().iter().map(|x| x.size).sum();
    let (actor, norm) = fixture::nets(dim, &[512, 256, 256], 11);
    let with = PolicyArtifact::build(
        &t,
        &fixture::clip(),
        &actor,
        Some(&norm.clone().with_clip(None)),
    )
    .unwrap();
    check(&with, 5, 2);
    let without = PolicyArtifact::build(&t, &fixture::clip(), &actor, None).unwrap();
    check(&without, 5, 3);
}

#[test]
fn export_writes_the_model_and_its_json() {
    let a = fixture::artifact(&[16]);
    let dir = std::env::temp_dir().join(format!("haic_deploy_onnx_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let onnx = dir.join("policy.onnx");
    let json = export_onnx(&a, &onnx, Some(&dir.join("policy.haic"))).unwrap();
    assert_eq!(json, dir.join("policy.json"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["onnx"]["input"], INPUT_NAME);
    assert_eq!(v["onnx"]["output"], OUTPUT_NAME);
    assert_eq!(v["onnx"]["opset"], OPSET);
    assert_eq!(v["onnx"]["input_shape"][1], a.policy_dim());
    assert_eq!(v["runtime_artifact"], "policy.haic");
    assert_eq!(v["contract"]["format"], "haic-policy");
    assert_eq!(v["contract"]["joint_names"][0], "left_hip_pitch_joint");
    assert_eq!(
        v["contract"]["observation"]["terms"][0]["name"],
        "base_ang_vel"
    );
    assert_eq!(v["contract"]["action_mapping"], "default_offset");
    assert_eq!(v["reference_table"], "policy.reference.npy");
    let t = haic_core::npy::read_npy(&dir.join("policy.reference.npy")).unwrap();
    assert_eq!(t.shape, [a.reference.frames, a.reference.dim]);
    assert_eq!(
        t.to_f64_vec(),
        a.reference
            .table
            .iter()
            .map(|&x| x as f64)
            .collect::<Vec<_>>()
    );
    let st = haic_core::npy::read_npy(&dir.join("policy.reference_static.npy")).unwrap();
    assert_eq!(st.shape, [a.reference.static_part.len()]);
    let bytes = std::fs::read(&onnx).unwrap();
    tract_onnx::onnx().model_for_read(&mut &bytes[..]).unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

/// A teacher with a privileged encoder: the graph slices `obs` after the normalizer, encodes
/// the privileged columns, concatenates and runs the actor. Both outputs (`actions`,
/// `priv_feature`) equal haic-nn's encoder → concat → actor within 1e-5, with and without the
/// normalizer (and its clip), at a small and at the authors' sizes (Q → [256] → 256, actor
/// [512, 256, 256]).
#[test]
fn encoded_teacher_onnx_matches_haic_nn() {
    for (p, q, enc_hidden, latent, actor_hidden, clip, seed) in [
        (
            7usize,
            5usize,
            vec![6usize],
            4usize,
            vec![16usize, 8],
            Some(3.0f32),
            1u64,
        ),
        (650, 731, vec![256], 256, vec![512, 256, 256], None, 2),
    ] {
        let mut rng = Rng::new(seed);
        let enc_sizes = [&[q][..], &enc_hidden, &[latent]].concat();
        let encoder =
            Mlp::new(&enc_sizes, Activation::Elu, Activation::Identity, &mut rng).unwrap();
        let actor_sizes = [&[p + latent][..], &actor_hidden, &[23]].concat();
        let actor = Mlp::new(
            &actor_sizes,
            Activation::Elu,
            Activation::Identity,
            &mut rng,
        )
        .unwrap();
        let d = p + q;
        let mut norm = RunningNorm::new(d).with_eps(1e-2).with_clip(clip);
        let mut batch = vec![0f32; 32 * d];
        rng.fill_normal(&mut batch);
        for (i, v) in batch.iter_mut().enumerate() {
            *v = *v * (0.5 + (i % d) as f32 * 0.01) + (i % 7) as f32 * 0.1;
        }
        norm.update(&batch);
        for with_norm in [true, false] {
            let n = with_norm.then_some((&norm, norm.eps(), clip));
            let bytes = encoded_mlp_onnx_bytes(&actor, &encoder, p, n, "test", &[]);
            let model = tract_onnx::onnx()
                .model_for_read(&mut &bytes[..])
                .expect("tract reads the model")
                .into_optimized()
                .expect("optimizes")
                .into_runnable()
                .expect("runnable");
            let (mut fe, mut fa) = (FrozenMlp::new(&encoder), FrozenMlp::new(&actor));
            for _ in 0..3 {
                let x: Vec<f32> = (0..d).map(|_| rng.uniform_range(-6.0, 6.0)).collect();
                let out = model
                    .run(tvec!(Tensor::from_shape(&[1, d], &x)
                        .unwrap()
                        .into_tvalue()))
                    .expect("runs");
                assert_eq!(
                    (out[0].shape(), out[1].shape()),
                    (&[1, 23][..], &[1, latent][..])
                );
                let y: Vec<f32> = out[0]
                    .to_plain_array_view::<f32>()
                    .unwrap()
                    .iter()
                    .copied()
                    .collect();
                let z: Vec<f32> = out[1]
                    .to_plain_array_view::<f32>()
                    .unwrap()
                    .iter()
                    .copied()
                    .collect();
                let mut xn = x.clone();
                if with_norm {
                    norm.normalize(&mut xn);
                }
                let lat = fe.forward_one(&xn[p..]).to_vec();
                let head: Vec<f32> = xn[..p].iter().chain(&lat).copied().collect();
                let want = fa.forward_one(&head);
                for (i, (a, b)) in z.iter().zip(&lat).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-5,
                        "{PRIV_FEATURE_NAME}[{i}]: onnx {a} vs haic-nn {b}"
                    );
                }
                for (i, (a, b)) in y.iter().zip(want).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-5,
                        "{OUTPUT_NAME}[{i}]: onnx {a} vs haic-nn {b}"
                    );
                }
            }
        }
    }
}

/// The contract travels in the model itself (issue 28): tract's metadata API reads back the whole
/// contract under `haic_contract` and the flat mjlab-style keys (gains, default pose, joint order,
/// action scale, observation layout, rate), each equal to the artifact's values bit for bit, so a
/// deploy stack of another project can run the ONNX file without `policy.json` or our code.
#[test]
fn onnx_metadata_carries_the_contract() {
    let a = fixture::artifact(&[16]);
    let bytes = policy_onnx_bytes(&a);
    let model = tract_onnx::onnx()
        .model_for_read(&mut &bytes[..])
        .expect("tract reads the model");
    let prop = |key: &str| -> String {
        model
            .properties
            .get(&format!("onnx.metadata_props.{key}"))
            .unwrap_or_else(|| panic!("metadata `{key}` missing"))
            .to_plain_array_view::<String>()
            .expect("a string tensor")
            .iter()
            .next()
            .expect("a scalar")
            .clone()
    };
    let floats = |key: &str| -> Vec<f64> {
        prop(key)
            .split(',')
            .map(|v| v.parse::<f64>().expect("a number"))
            .collect()
    };
    let c = &a.contract;
    let whole: haic_deploy::PolicyContract =
        serde_json::from_str(&prop(haic_deploy::onnx_metadata::CONTRACT_KEY)).unwrap();
    assert_eq!(&whole, c);
    let names: Vec<String> = prop("joint_names").split(',').map(String::from).collect();
    assert_eq!(names, haic_core::robot::JOINT_NAMES);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&floats("joint_stiffness")), bits(&c.kp));
    assert_eq!(bits(&floats("joint_damping")), bits(&c.kd));
    assert_eq!(
        bits(&floats("default_joint_pos")),
        bits(&c.default_joint_pos)
    );
    assert_eq!(bits(&floats("action_scale")), bits(&c.action_scale));
    assert_eq!(c.action_scale.len(), 23);
    let action_names: Vec<String> = prop("action_joint_names")
        .split(',')
        .map(String::from)
        .collect();
    let want: Vec<String> = haic_core::robot::ACTION_JOINTS
        .iter()
        .map(|&j| haic_core::robot::JOINT_NAMES[j].to_string())
        .collect();
    assert_eq!(action_names, want);
    assert_eq!(prop("control_hz").parse::<f64>().unwrap(), 50.0);
    assert_eq!(prop("action_mapping"), "default_offset");
    let obs: Vec<String> = prop("observation_names")
        .split(',')
        .map(String::from)
        .collect();
    let dims: Vec<usize> = prop("observation_dims")
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(obs[0], "base_ang_vel");
    assert_eq!(obs.len(), c.observation.terms.len());
    assert_eq!(dims.iter().sum::<usize>(), a.policy_dim());
    assert_eq!(
        prop("observation_dim").parse::<usize>().unwrap(),
        a.policy_dim()
    );
    assert_eq!(prop("normalizer_in_graph"), "true");
    assert_eq!(prop("task"), c.task);
}
