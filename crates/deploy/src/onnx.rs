//! ONNX export of the deployable policy: a standard ONNX model (IR version [`IR_VERSION`],
//! opset [`OPSET`]) written with a small protobuf encoder (no protobuf crate).
//!
//! Graph (`haic_policy`):
//!
//! ```text
//! obs [1, D] float32
//!   → Sub(obs_mean [D]) → Div(obs_std [D])            (normalizer: std = √var + eps; omitted without one)
//!   → Clip(obs_clip_min, obs_clip_max)                  (only when the normalizer clips)
//!   → Gemm(actor.0.weight [h1, D], actor.0.bias [h1], transB = 1) → Elu(alpha = 1)
//!   → …                                                 (one Gemm + Elu per hidden layer)
//!   → Gemm(actor.L.weight [23, hL], actor.L.bias [23], transB = 1)
//! actions [1, 23] float32                               (the mean action; targets = default + scale·a)
//! ```
//!
//! A teacher whose actor has the privileged encoder ([`encoded_mlp_onnx_bytes`]) reads
//! `policy ++ privileged` and splits it after normalization:
//!
//! ```text
//! obs [1, P + Q] → (normalizer) → x
//!   x → Slice(axis 1, [0, P))     → obs_policy [1, P]
//!   x → Slice(axis 1, [P, P + Q)) → obs_privileged [1, Q]
//!        → Gemm(priv_encoder.0.…) → Elu → … → Gemm(priv_encoder.K.…) → priv_feature [1, L]
//!   Concat(obs_policy, priv_feature; axis 1) → actor_input [1, P + L]
//!   → the actor's Gemm/Elu stack as above → actions [1, 23]
//! ```
//!
//! Its outputs are `actions` and `priv_feature` (the latent the student's privilege adapter
//! regresses).
//!
//! The model's `metadata_props` carry the contract JSON under `haic_contract` (without the
//! reference table) and its gains, joint order, action scale, observation layout and rates as
//! flat mjlab-style keys ([`crate::onnx_metadata`]); [`export_onnx`] also writes it as
//! `policy.json` beside the model.
//!
//! Field numbers are those of `onnx/onnx.proto` (ModelProto: ir_version 1, producer_name 2,
//! producer_version 3, doc_string 6, graph 7, opset_import 8, metadata_props 14; GraphProto:
//! node 1, name 2, initializer 5, input 11, output 12; NodeProto: input 1, output 2, name 3,
//! op_type 4, attribute 5; AttributeProto: name 1, f 2, i 3, type 20; TensorProto: dims 1,
//! data_type 2 (FLOAT 1, INT64 7), name 8, raw_data 9; ValueInfoProto: name 1, type 2; TypeProto: tensor_type 1;
//! TypeProto.Tensor: elem_type 1, shape 2; TensorShapeProto: dim 1; Dimension: dim_value 1;
//! OperatorSetIdProto: domain 1, version 2; StringStringEntryProto: key 1, value 2).

use std::path::{Path, PathBuf};

use haic_core::contract::{OBJECT_STATE_DIM, POINTS_PER_OBJECT, PROJECTED_DIM};
use haic_nn::Activation;
use serde::Serialize;

use crate::artifact::{ArtifactError, PolicyArtifact};
use crate::policy_contract::PolicyContract;

/// ONNX IR version written (7 = ONNX 1.6+, read by every current runtime).
pub const IR_VERSION: i64 = 7;
/// Default-domain opset written.
pub const OPSET: i64 = 13;
/// Input name.
pub const INPUT_NAME: &str = "obs";
/// Output name.
pub const OUTPUT_NAME: &str = "actions";
/// Second output of a model with a privileged encoder: the latent `[1, L]`.
pub const PRIV_FEATURE_NAME: &str = "priv_feature";

const FLOAT: i64 = 1; // TensorProto.DataType.FLOAT
const INT64: i64 = 7; // TensorProto.DataType.INT64
const ATTR_FLOAT: i64 = 1;
const ATTR_INT: i64 = 2;

/// A protobuf message under construction.
///
/// Why a hand-written encoder and not `prost` (0.14.6, already in Cargo.lock through tract-onnx, a
/// dev-dependency): the wire encoder is these 34 lines (varint, tag, int, float, bytes), and the
/// message builders below would stay (as prost structs of the 12 ONNX messages we write, declared
/// by hand or generated from `onnx.proto` by prost-build with `protoc` at build time). As a normal
/// dependency of haic-deploy, which builds for the robot's PC, prost would add prost,
/// prost-derive, bytes, itertools, either, anyhow and a second syn major (2.0 beside the 3.0 there)
/// to the 49 crates of `cargo tree -p haic-deploy -e normal --no-default-features` (measured:
/// +7 crates; +5 of the 105 with `dds`). Replacing it would also have to prove the written graph
/// the same (tests/onnx.rs and haic's cli_glue.rs run it in tract; the fingerprint hashes the
/// bytes).
#[derive(Default)]
struct Msg(Vec<u8>);

impl Msg {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.0.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.0.push(v as u8);
    }
    fn tag(&mut self, field: u32, wire: u8) {
        self.varint(((field as u64) << 3) | wire as u64);
    }
    fn int(&mut self, field: u32, v: i64) {
        self.tag(field, 0);
        self.varint(v as u64);
    }
    fn float(&mut self, field: u32, v: f32) {
        self.tag(field, 5);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn bytes(&mut self, field: u32, b: &[u8]) {
        self.tag(field, 2);
        self.varint(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    fn str(&mut self, field: u32, s: &str) {
        self.bytes(field, s.as_bytes());
    }
    fn msg(&mut self, field: u32, m: Msg) {
        self.bytes(field, &m.0);
    }
}

fn tensor(name: &str, dims: &[usize], data: &[f32]) -> Msg {
    assert_eq!(dims.iter().product::<usize>(), data.len(), "tensor {name}");
    let mut t = Msg::default();
    for &d in dims {
        t.int(1, d as i64);
    }
    t.int(2, FLOAT);
    t.str(8, name);
    let raw: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
    t.bytes(9, &raw);
    t
}

fn tensor_i64(name: &str, data: &[i64]) -> Msg {
    let mut t = Msg::default();
    t.int(1, data.len() as i64);
    t.int(2, INT64);
    t.str(8, name);
    let raw: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
    t.bytes(9, &raw);
    t
}

fn value_info(name: &str, dims: &[usize]) -> Msg {
    let mut shape = Msg::default();
    for &d in dims {
        let mut dim = Msg::default();
        dim.int(1, d as i64);
        shape.msg(1, dim);
    }
    let mut tt = Msg::default();
    tt.int(1, FLOAT);
    tt.msg(2, shape);
    let mut ty = Msg::default();
    ty.msg(1, tt);
    let mut v = Msg::default();
    v.str(1, name);
    v.msg(2, ty);
    v
}

enum Attr {
    F(f32),
    I(i64),
}

fn node(op: &str, name: &str, inputs: &[&str], output: &str, attrs: &[(&str, Attr)]) -> Msg {
    let mut n = Msg::default();
    for i in inputs {
        n.str(1, i);
    }
    n.str(2, output);
    n.str(3, name);
    n.str(4, op);
    for (an, av) in attrs {
        let mut a = Msg::default();
        a.str(1, an);
        match av {
            Attr::F(f) => {
                a.float(2, *f);
                a.int(20, ATTR_FLOAT);
            }
            Attr::I(i) => {
                a.int(3, *i);
                a.int(20, ATTR_INT);
            }
        }
        n.msg(5, a);
    }
    n
}

/// [`haic_core::fs::write_atomic`] with the error as an [`ArtifactError`] naming `path`.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ArtifactError> {
    haic_core::fs::write_atomic(path, bytes).map_err(|source| ArtifactError::Io {
        file: path.display().to_string(),
        source,
    })
}

/// The ONNX model bytes of `a`'s actor with its normalizer (and, for a student, its world model:
/// [`student_onnx_bytes`]).
pub fn policy_onnx_bytes(a: &PolicyArtifact) -> Vec<u8> {
    let norm = a
        .norm
        .as_ref()
        .zip(a.contract.normalizer.as_ref())
        .map(|(n, spec)| (n, spec.eps, spec.clip));
    let metadata = crate::onnx_metadata::metadata_props(&a.contract);
    if let Some(st) = &a.student {
        return student_onnx_bytes(&a.actor, st, norm, &metadata);
    }
    mlp_onnx_bytes(&a.actor, norm, "HAIC deployable policy: normalized `policy` observation -> mean action (23 joints, haic_core::robot::ACTION_JOINTS order)", &metadata)
}

/// An input normalizer for the graph: running statistics, the eps added to the std, the clip.
pub type OnnxNorm<'a> = (&'a haic_nn::RunningNorm, f64, Option<f32>);

/// Nodes and initializers of a graph under construction.
#[derive(Default)]
struct Graph {
    nodes: Vec<Msg>,
    inits: Vec<Msg>,
}

impl Graph {
    /// `(x − mean)/(std + eps)`, clipped when the normalizer clips; returns the output's name.
    fn normalizer(&mut self, x: &str, dim: usize, norm: Option<OnnxNorm<'_>>) -> String {
        let Some((n, eps, clip)) = norm else {
            return x.to_string();
        };
        let mean: Vec<f32> = n.mean().iter().map(|&m| m as f32).collect();
        let std: Vec<f32> = n.var().iter().map(|&v| (v.sqrt() + eps) as f32).collect();
        self.inits.push(tensor("obs_mean", &[dim], &mean));
        self.inits.push(tensor("obs_std", &[dim], &std));
        self.nodes.push(node(
            "Sub",
            "norm_sub",
            &[x, "obs_mean"],
            "obs_centered",
            &[],
        ));
        self.nodes.push(node(
            "Div",
            "norm_div",
            &["obs_centered", "obs_std"],
            "obs_normalized",
            &[],
        ));
        let mut x = "obs_normalized".to_string();
        if let Some(c) = clip {
            self.inits.push(tensor("obs_clip_min", &[], &[-c]));
            self.inits.push(tensor("obs_clip_max", &[], &[c]));
            self.nodes.push(node(
                "Clip",
                "norm_clip",
                &[&x, "obs_clip_min", "obs_clip_max"],
                "obs_clipped",
                &[],
            ));
            x = "obs_clipped".into();
        }
        x
    }

    /// One Gemm (+ Elu) per layer of `mlp` from `x`: weights `{tensors}.{i}.weight` /
    /// `.bias`, nodes and intermediate values prefixed `{nodes}`; the last layer writes `out`.
    fn mlp(&mut self, mlp: &haic_nn::Mlp, tensors: &str, nodes: &str, x: &str, out: &str) {
        let layers = mlp.layers();
        let v = &mlp.params.values;
        let mut x = x.to_string();
        for (i, l) in layers.iter().enumerate() {
            let (wn, bn) = (
                format!("{tensors}.{i}.weight"),
                format!("{tensors}.{i}.bias"),
            );
            self.inits
                .push(tensor(&wn, &[l.out_dim, l.in_dim], l.weight(v)));
            self.inits.push(tensor(&bn, &[l.out_dim], l.bias(v)));
            let last = i + 1 == layers.len();
            let pre = match (last, l.activation) {
                (true, Activation::Identity) => out.to_string(),
                _ => format!("{nodes}layer{i}_linear"),
            };
            self.nodes.push(node(
                "Gemm",
                &format!("{nodes}layer{i}_gemm"),
                &[&x, &wn, &bn],
                &pre,
                &[
                    ("alpha", Attr::F(1.0)),
                    ("beta", Attr::F(1.0)),
                    ("transB", Attr::I(1)),
                ],
            ));
            x = match l.activation {
                Activation::Identity => pre,
                Activation::Elu => {
                    let o = if last {
                        out.to_string()
                    } else {
                        format!("{nodes}layer{i}_elu")
                    };
                    self.nodes.push(node(
                        "Elu",
                        &format!("{nodes}layer{i}_act"),
                        &[&pre],
                        &o,
                        &[("alpha", Attr::F(1.0))],
                    ));
                    o
                }
            };
        }
    }

    /// Columns `[from, to)` of the `[1, ·]` value `x` (`Slice`, opset 13: starts, ends and axes
    /// as int64 initializers) into `out`.
    fn slice_cols(&mut self, x: &str, from: usize, to: usize, out: &str) {
        let (s, e, a) = (
            format!("{out}_starts"),
            format!("{out}_ends"),
            format!("{out}_axes"),
        );
        self.inits.push(tensor_i64(&s, &[from as i64]));
        self.inits.push(tensor_i64(&e, &[to as i64]));
        self.inits.push(tensor_i64(&a, &[1]));
        self.nodes.push(node(
            "Slice",
            &format!("{out}_slice"),
            &[x, &s, &e, &a],
            out,
            &[],
        ));
    }

    /// `[1, 1]`: the L2 norm of the `[1, 3]` value `x`, at least `eps` (`Max` with a scalar).
    fn norm3(&mut self, x: &str, out: &str) {
        self.nodes.push(node(
            "Mul",
            &format!("{out}_sq"),
            &[x, x],
            &format!("{out}_sq"),
            &[],
        ));
        self.nodes.push(node(
            "ReduceSum",
            &format!("{out}_sum"),
            &[&format!("{out}_sq"), "axes_1"],
            &format!("{out}_sum"),
            &[("keepdims", Attr::I(1))],
        ));
        self.nodes.push(node(
            "Sqrt",
            &format!("{out}_sqrt"),
            &[&format!("{out}_sum")],
            &format!("{out}_sqrt"),
            &[],
        ));
        self.nodes.push(node(
            "Max",
            &format!("{out}_max"),
            &[&format!("{out}_sqrt"), "norm_eps"],
            out,
            &[],
        ));
    }

    /// `out = a·b − c·d` of four `[1, 1]` values.
    fn cross_term(&mut self, [a, b, c, d]: [&str; 4], out: &str) {
        self.nodes.push(node(
            "Mul",
            &format!("{out}_ab"),
            &[a, b],
            &format!("{out}_ab"),
            &[],
        ));
        self.nodes.push(node(
            "Mul",
            &format!("{out}_cd"),
            &[c, d],
            &format!("{out}_cd"),
            &[],
        ));
        self.nodes.push(node(
            "Sub",
            &format!("{out}_sub"),
            &[&format!("{out}_ab"), &format!("{out}_cd")],
            out,
            &[],
        ));
    }

    /// The projected cloud `[1, 384]` of object `o` (prefix `pre`) from the `[1, 21·O]` state:
    /// `R̂` from entries `3..9` (Gram–Schmidt or raw, `haic_core::rot6`), `P'` = `P·[b₁; b₂; b₃] + p̂`.
    fn projection(
        &mut self,
        state: &str,
        o: usize,
        points: &[f32],
        form: haic_core::rot6::RotationForm,
        pre: &str,
    ) -> String {
        let base = o * OBJECT_STATE_DIM;
        let v = |n: &str| format!("{pre}{n}");
        self.slice_cols(state, base, base + 3, &v("p"));
        self.slice_cols(state, base + 3, base + 6, &v("a1"));
        self.slice_cols(state, base + 6, base + 9, &v("a2"));
        let (b1, b2) = match form {
            haic_core::rot6::RotationForm::Raw => (v("a1"), v("a2")),
            haic_core::rot6::RotationForm::GramSchmidt => {
                self.norm3(&v("a1"), &v("n1"));
                self.nodes.push(node(
                    "Div",
                    &v("b1_div"),
                    &[&v("a1"), &v("n1")],
                    &v("b1"),
                    &[],
                ));
                self.nodes.push(node(
                    "Mul",
                    &v("c_mul"),
                    &[&v("b1"), &v("a2")],
                    &v("c_prod"),
                    &[],
                ));
                self.nodes.push(node(
                    "ReduceSum",
                    &v("c_sum"),
                    &[&v("c_prod"), "axes_1"],
                    &v("c"),
                    &[("keepdims", Attr::I(1))],
                ));
                self.nodes
                    .push(node("Mul", &v("cb1"), &[&v("c"), &v("b1")], &v("cb1"), &[]));
                self.nodes.push(node(
                    "Sub",
                    &v("u2_sub"),
                    &[&v("a2"), &v("cb1")],
                    &v("u2"),
                    &[],
                ));
                self.norm3(&v("u2"), &v("n2"));
                self.nodes.push(node(
                    "Div",
                    &v("b2_div"),
                    &[&v("u2"), &v("n2")],
                    &v("b2"),
                    &[],
                ));
                (v("b1"), v("b2"))
            }
        };
        for (col, name) in [(&b1, "x1"), (&b2, "x2")] {
            for (k, c) in ["x", "y", "z"].iter().enumerate() {
                self.slice_cols(col, k, k + 1, &v(&format!("{name}{c}")));
            }
        }
        // b₃ = b₁ × b₂, component by component.
        let (e, f) = (
            |c: &str| v(&format!("x1{c}")),
            |c: &str| v(&format!("x2{c}")),
        );
        self.cross_term([&e("y"), &f("z"), &e("z"), &f("y")], &v("b3x"));
        self.cross_term([&e("z"), &f("x"), &e("x"), &f("z")], &v("b3y"));
        self.cross_term([&e("x"), &f("y"), &e("y"), &f("x")], &v("b3z"));
        self.nodes.push(node(
            "Concat",
            &v("b3_cat"),
            &[&v("b3x"), &v("b3y"), &v("b3z")],
            &v("b3"),
            &[("axis", Attr::I(1))],
        ));
        self.nodes.push(node(
            "Concat",
            &v("m_cat"),
            &[&b1, &b2, &v("b3")],
            &v("m"),
            &[("axis", Attr::I(0))],
        ));
        self.inits
            .push(tensor(&v("points"), &[POINTS_PER_OBJECT, 3], points));
        self.nodes.push(node(
            "MatMul",
            &v("rot"),
            &[&v("points"), &v("m")],
            &v("rotated"),
            &[],
        ));
        self.nodes.push(node(
            "Add",
            &v("shift"),
            &[&v("rotated"), &v("p")],
            &v("moved"),
            &[],
        ));
        self.nodes.push(node(
            "Reshape",
            &v("flat"),
            &[&v("moved"), "shape_1_384"],
            &v("projected"),
            &[],
        ));
        v("projected")
    }

    /// The model: this graph with input `obs [1, in_dim]` and the `outputs` `(name, width)`.
    fn model(
        self,
        doc: &str,
        in_dim: usize,
        outputs: &[(&str, usize)],
        metadata: &[(String, String)],
    ) -> Vec<u8> {
        let mut g = Msg::default();
        for n in self.nodes {
            g.msg(1, n);
        }
        g.str(2, "haic_policy");
        for t in self.inits {
            g.msg(5, t);
        }
        g.str(10, doc);
        g.msg(11, value_info(INPUT_NAME, &[1, in_dim]));
        for (name, width) in outputs {
            g.msg(12, value_info(name, &[1, *width]));
        }
        let mut m = Msg::default();
        m.int(1, IR_VERSION);
        m.str(2, "haic");
        m.str(3, env!("CARGO_PKG_VERSION"));
        m.str(
            6,
            "HAIC policy for the Unitree G1 (29 DoF); contract in metadata `haic_contract`",
        );
        m.msg(7, g);
        let mut opset = Msg::default();
        opset.str(1, "");
        opset.int(2, OPSET);
        m.msg(8, opset);
        for (key, value) in metadata {
            let mut meta = Msg::default();
            meta.str(1, key);
            meta.str(2, value);
            m.msg(14, meta);
        }
        m.0
    }
}

/// The ONNX model bytes of any actor MLP with an optional input normalizer `(stats, eps, clip)`
/// ((x − mean)/(std + eps), clipped): `obs [1, in] → actions [1, out]`. `metadata` is stored as
/// the model's metadata (`metadata_props`, in order; [`crate::onnx_metadata`] builds a policy's).
pub fn mlp_onnx_bytes(
    actor: &haic_nn::Mlp,
    norm: Option<OnnxNorm<'_>>,
    doc: &str,
    metadata: &[(String, String)],
) -> Vec<u8> {
    let dim = actor.in_dim();
    let mut g = Graph::default();
    let x = g.normalizer(INPUT_NAME, dim, norm);
    g.mlp(actor, "actor", "", &x, OUTPUT_NAME);
    g.model(doc, dim, &[(OUTPUT_NAME, actor.out_dim())], metadata)
}

/// The ONNX model bytes of an actor behind a privileged encoder (see the module docs):
/// `obs [1, split + Q]` is normalized (optional `norm` over all `split + Q` features), its
/// columns `[split, split + Q)` go through `encoder` (`Q → … → L`) and the actor MLP
/// (`split + L → … → out`) reads `obs_policy ++ priv_feature`. Outputs `actions [1, out]` and
/// `priv_feature [1, L]`.
///
/// # Panics
/// If the widths do not fit together (`actor.in_dim() != split + L`) or the normalizer's width
/// is not `split + Q`.
pub fn encoded_mlp_onnx_bytes(
    actor: &haic_nn::Mlp,
    encoder: &haic_nn::Mlp,
    split: usize,
    norm: Option<OnnxNorm<'_>>,
    doc: &str,
    metadata: &[(String, String)],
) -> Vec<u8> {
    let (q, l) = (encoder.in_dim(), encoder.out_dim());
    let dim = split + q;
    assert_eq!(
        actor.in_dim(),
        split + l,
        "encoded_mlp_onnx_bytes: the actor must read {split} + {l} features"
    );
    if let Some((n, ..)) = norm {
        assert_eq!(
            n.dim(),
            dim,
            "encoded_mlp_onnx_bytes: the normalizer must cover {dim} features"
        );
    }
    let mut g = Graph::default();
    let x = g.normalizer(INPUT_NAME, dim, norm);
    g.slice_cols(&x, 0, split, "obs_policy");
    g.slice_cols(&x, split, dim, "obs_privileged");
    g.mlp(
        encoder,
        "priv_encoder",
        "priv_encoder_",
        "obs_privileged",
        PRIV_FEATURE_NAME,
    );
    g.nodes.push(node(
        "Concat",
        "actor_input_concat",
        &["obs_policy", PRIV_FEATURE_NAME],
        "actor_input",
        &[("axis", Attr::I(1))],
    ));
    g.mlp(actor, "actor", "", "actor_input", OUTPUT_NAME);
    g.model(
        doc,
        dim,
        &[(OUTPUT_NAME, actor.out_dim()), (PRIV_FEATURE_NAME, l)],
        metadata,
    )
}

/// Output of a student's model: the object adapter's state estimate `[1, 21·O]`.
pub const OBJECT_STATE_NAME: &str = "object_state";

/// The ONNX model bytes of a student (module docs of [`crate::student`]):
///
/// ```text
/// obs [1, P] → (normalizer) → x
///   x → object adapter (Gemm/Elu) → object_state [1, 21·O]
///   per object o: Slice p̂, a₁, a₂ → R̂ (Gram–Schmidt: ReduceSum/Sqrt/Max/Div; or raw) → b₃ = b₁ × b₂
///                 → MatMul(points_o [128, 3], [b₁; b₂; b₃]) + p̂ → Reshape [1, 384]
///   Concat(x, object_state slices (k per object), projections) → privilege adapter → latent [1, L]
///   Concat(x, latent) → actor → actions [1, 23]
/// ```
///
/// Outputs `actions` and `object_state`. The clouds are constants of the graph.
///
/// # Panics
/// If the networks' widths do not fit the spec (the artifact's validation checks them).
pub fn student_onnx_bytes(
    actor: &haic_nn::Mlp,
    st: &crate::student::StudentNet,
    norm: Option<OnnxNorm<'_>>,
    metadata: &[(String, String)],
) -> Vec<u8> {
    let spec = &st.spec;
    let p = st.object.in_dim();
    assert_eq!(
        actor.in_dim(),
        p + spec.latent_dim,
        "student_onnx_bytes: actor input"
    );
    let mut g = Graph::default();
    let x = g.normalizer(INPUT_NAME, p, norm);
    g.mlp(
        &st.object,
        "student.object",
        "object_",
        &x,
        OBJECT_STATE_NAME,
    );
    g.inits.push(tensor_i64("axes_1", &[1]));
    g.inits
        .push(tensor("norm_eps", &[], &[haic_core::rot6::NORM_EPS as f32]));
    g.inits
        .push(tensor_i64("shape_1_384", &[1, PROJECTED_DIM as i64]));
    let mut parts = vec![x.clone()];
    let k = spec.state_entries;
    for o in 0..spec.num_objects {
        if k > 0 {
            let name = format!("object{o}_state_in");
            g.slice_cols(
                OBJECT_STATE_NAME,
                o * OBJECT_STATE_DIM,
                o * OBJECT_STATE_DIM + k,
                &name,
            );
            parts.push(name);
        }
    }
    if spec.points {
        for o in 0..spec.num_objects {
            let pts = &st.points[o * PROJECTED_DIM..(o + 1) * PROJECTED_DIM];
            parts.push(g.projection(
                OBJECT_STATE_NAME,
                o,
                pts,
                spec.rotation,
                &format!("object{o}_"),
            ));
        }
    }
    let refs: Vec<&str> = parts.iter().map(|s| s.as_str()).collect();
    g.nodes.push(node(
        "Concat",
        "privilege_input_concat",
        &refs,
        "privilege_input",
        &[("axis", Attr::I(1))],
    ));
    g.mlp(
        &st.privilege,
        "student.privilege",
        "privilege_",
        "privilege_input",
        "latent",
    );
    g.nodes.push(node(
        "Concat",
        "actor_input_concat",
        &[&x, "latent"],
        "actor_input",
        &[("axis", Attr::I(1))],
    ));
    g.mlp(actor, "actor", "", "actor_input", OUTPUT_NAME);
    let doc = "HAIC student: normalized `policy` observation -> world model (object adapter, projection, privilege adapter) -> actor -> mean action (23 joints, haic_core::robot::ACTION_JOINTS order)";
    g.model(
        doc,
        p,
        &[
            (OUTPUT_NAME, actor.out_dim()),
            (OBJECT_STATE_NAME, st.object.out_dim()),
        ],
        metadata,
    )
}

/// How the ONNX model is fed (the `onnx` block of `policy.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OnnxInfo {
    pub file: String,
    pub ir_version: i64,
    pub opset: i64,
    pub input: String,
    pub input_shape: [usize; 2],
    pub output: String,
    pub output_shape: [usize; 2],
    /// Whether the model normalizes its input itself (it does when the artifact has a normalizer).
    pub includes_normalizer: bool,
}

/// `policy.json`: the contract plus the ONNX I/O description.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OnnxSidecar<'a> {
    pub onnx: OnnxInfo,
    /// `.npy` f32 `[T, reference.dim]`: per clip frame, the observation's values from
    /// `observation.reference_offset` on (row = `proprio ++ table[t] ++ static`).
    pub reference_table: String,
    /// `.npy` f32 `[reference.static_dim]`: the frame-independent tail (point clouds).
    pub reference_static: String,
    /// The runtime artifact with the reference table (`policy.haic`), when written alongside.
    pub runtime_artifact: Option<String>,
    pub contract: &'a PolicyContract,
}

/// Writes `onnx_path` (the model), the contract JSON beside it (`onnx_path` with extension
/// `json`) and the reference table as `.npy` (`<stem>.reference.npy` `[T, dim]` and
/// `<stem>.reference_static.npy`), so that an ONNX consumer has the whole observation;
/// `runtime_artifact` names the `.haic` file in the JSON. Returns the JSON's path.
pub fn export_onnx(
    a: &PolicyArtifact,
    onnx_path: &Path,
    runtime_artifact: Option<&Path>,
) -> Result<PathBuf, ArtifactError> {
    write_file(onnx_path, &policy_onnx_bytes(a))?;
    let json_path = onnx_path.with_extension("json");
    let name = |p: &Path| {
        p.file_name().map_or(p.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        })
    };
    let r = &a.reference;
    let (table_path, static_path) = (
        onnx_path.with_extension("reference.npy"),
        onnx_path.with_extension("reference_static.npy"),
    );
    for (p, shape, data) in [
        (&table_path, vec![r.frames, r.dim], &r.table),
        (&static_path, vec![r.static_part.len()], &r.static_part),
    ] {
        let bytes =
            haic_core::npy::encode_npy(&haic_core::npy::NpyArray::from_f32(shape, data.clone()));
        write_file(p, &bytes)?;
    }
    let side = OnnxSidecar {
        reference_table: name(&table_path),
        reference_static: name(&static_path),
        onnx: OnnxInfo {
            file: name(onnx_path),
            ir_version: IR_VERSION,
            opset: OPSET,
            input: INPUT_NAME.into(),
            input_shape: [1, a.policy_dim()],
            output: OUTPUT_NAME.into(),
            output_shape: [1, a.actor.out_dim()],
            includes_normalizer: a.norm.is_some(),
        },
        runtime_artifact: runtime_artifact.map(name),
        contract: &a.contract,
    };
    let text = serde_json::to_string_pretty(&side).expect("the sidecar serializes");
    write_file(&json_path, text.as_bytes())?;
    Ok(json_path)
}
