//! The deployable policy artifact: one versioned file with the actor network, its observation
//! normalizer, the observation contract and the per-frame reference table, so that the robot-side
//! runtime ([`crate::runtime::PolicyRuntime`]) needs neither MuJoCo nor a clip loader.
//!
//! # File format (`policy.haic`, format `haic-policy` version [`ARTIFACT_VERSION`])
//!
//! A [`haic_nn::Checkpoint`] (magic `HAIC-NN\n`, version 1, FNV-1a checksum) with these tensors:
//!
//! | tensor | dtype, shape | what |
//! |---|---|---|
//! | `contract.json` | u64 `[⌈n/8⌉]` | the [`PolicyContract`] as UTF-8 JSON, 8 bytes per u64 (little-endian, zero padded) |
//! | `contract.json_bytes` | u64 `[1]` | `n`, the JSON length in bytes |
//! | `actor.sizes`, `actor.activations`, `actor.{i}.weight`, `actor.{i}.bias` | | the actor MLP ([`Mlp::save`] layout; weights `[out, in]`) |
//! | `norm.mean`, `norm.var`, `norm.count`, `norm.config` | | the observation normalizer ([`RunningNorm::save`] layout), only when the contract's `normalizer` is set |
//! | `reference.table` | f32 `[T, ref_dim]` | per clip frame, the frame-dependent reference part of the `policy` observation |
//! | `reference.static` | f32 `[static_dim]` | the frame-independent tail (the canonical point clouds) |
//! | `student.object.*`, `student.privilege.*` | | a student only: its (EMA) object and privilege adapters ([`Mlp::save`] layout) |
//! | `student.points` | f32 `[O, 128, 3]` | a student only: the canonical clouds its projection moves |
//!
//! The `policy` observation row is `proprio ++ reference.table[t] ++ reference.static`: the first
//! five terms (`base_ang_vel`, `projected_gravity`, `joint_pos_history`, `joint_vel`,
//! `prev_actions`) come from the robot, everything from `ref_phase` on depends only on the clip
//! frame `t`: [`haic_core::contract::write_reference_frame`] writes it, for the env's observation and
//! for this table alike.
//!
//! Loading ([`PolicyArtifact::load`], [`PolicyArtifact::from_checkpoint`]) validates everything the
//! runtime relies on; an error names the file, the field, what was expected and what was found.

use std::path::Path;

use haic_core::contract::{
    proprio_terms, write_reference_frame, ObsTerm, ReferenceLayout, TaskDescription, CONTROL_HZ,
    HISTORY_RING, POINTS_PER_OBJECT, PROJECTED_DIM, PROPRIO_TERMS,
};
use haic_core::motion::MotionClip;
use haic_core::robot::{ACTION_JOINTS, JOINT_NAMES, NUM_ACTIONS, NUM_JOINTS, TRACKED_BODY_NAMES};
use haic_nn::{Activation, Checkpoint, Mlp, RunningNorm};

use crate::policy_contract::{
    HistorySpec, NetworkSpec, NormalizerSpec, ObservationSpec, PolicyContract, ReferenceSpec,
};

/// The `format` string of every artifact.
pub const ARTIFACT_FORMAT: &str = "haic-policy";
/// The artifact format version written and read by this build.
pub const ARTIFACT_VERSION: u32 = 1;

/// Failures of building, saving or loading an artifact. Every variant names the file
/// (`<memory>` for one built in memory).
#[derive(Debug, thiserror::Error)]
pub enum ArtifactError {
    /// A contract field has a value this build cannot run.
    #[error("{file}: field `{field}`: expected {expected}, found {found}")]
    Contract {
        file: String,
        field: String,
        expected: String,
        found: String,
    },
    /// A tensor is missing or malformed.
    #[error("{file}: {source}")]
    Nn {
        file: String,
        #[source]
        source: haic_nn::NnError,
    },
    /// The contract JSON could not be (de)serialized.
    #[error("{file}: tensor `contract.json`: {message}")]
    Json { file: String, message: String },
    /// File I/O.
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
}

const MEMORY: &str = "<memory>";

fn contract_err(
    file: &str,
    field: &str,
    expected: impl std::fmt::Display,
    found: impl std::fmt::Display,
) -> ArtifactError {
    ArtifactError::Contract {
        file: file.into(),
        field: field.into(),
        expected: expected.to_string(),
        found: found.to_string(),
    }
}

/// The reference table of a clip: per frame the frame-dependent reference values, plus the
/// frame-independent tail.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTable {
    /// Frames `T`.
    pub frames: usize,
    /// Values per frame.
    pub dim: usize,
    /// `[T, dim]` row-major.
    pub table: Vec<f32>,
    /// `[static_dim]`: the point clouds (empty without them).
    pub static_part: Vec<f32>,
}

impl ReferenceTable {
    /// Row `t` (clamped to the last frame).
    pub fn row(&self, t: usize) -> &[f32] {
        let t = t.min(self.frames - 1);
        &self.table[t * self.dim..(t + 1) * self.dim]
    }
}

/// Builds the reference table of `clip` for `layout` with the function haic-env writes the
/// reference terms of the `policy` group with ([`write_reference_frame`]; noise off): phase `t/(T−1)`, future
/// reference joint positions of the action joints minus `default_joint_pos`, future keypoint
/// positions in the reference frame (origin under the reference root at `t` with z = 0, axes by
/// the reference root's heading), per object the two end-effector reference positions in that
/// frame and the two contact masks, then (static) per object its canonical point cloud.
///
/// Fails (naming the field) when the clip lacks a body, column or object the layout names.
pub fn build_reference_table(
    clip: &MotionClip,
    layout: &ReferenceLayout,
    default_joint_pos: &[f64; NUM_JOINTS],
) -> Result<ReferenceTable, ArtifactError> {
    let t_n = clip.num_frames();
    if t_n == 0 {
        return Err(contract_err(
            MEMORY,
            "reference.frames",
            "≥ 1 clip frame",
            0,
        ));
    }
    let nb = clip.num_bodies();
    for &k in layout
        .keypoints
        .iter()
        .chain(layout.objects.iter().flat_map(|o| o.eef_tracked.iter()))
    {
        if k >= nb {
            return Err(contract_err(
                MEMORY,
                "reference.keypoints",
                format!("body indices < {nb} (the clip's bodies)"),
                k,
            ));
        }
    }
    if clip.num_joints() < NUM_JOINTS {
        return Err(contract_err(
            MEMORY,
            "clip joint_names",
            format!("≥ {NUM_JOINTS} joints"),
            clip.num_joints(),
        ));
    }
    for ob in &layout.objects {
        if let Some(c) = ob.contact_col {
            if c >= clip.object_contact_cols() {
                return Err(contract_err(
                    MEMORY,
                    "reference.objects.contact_col",
                    format!("< {} (object_contact columns)", clip.object_contact_cols()),
                    c,
                ));
            }
        }
    }
    let dim: usize = layout
        .terms()
        .iter()
        .filter(|t| !t.name.starts_with("point_cloud_"))
        .map(|t| t.size)
        .sum();
    let mut table = Vec::with_capacity(t_n * dim);
    for t in 0..t_n {
        let start = table.len();
        write_reference_frame(
            clip,
            &layout.future_steps,
            &layout.keypoints,
            layout.objects.iter().copied(),
            default_joint_pos,
            t,
            &mut table,
        );
        debug_assert_eq!(table.len() - start, dim);
    }
    let mut static_part = Vec::new();
    if layout.point_cloud {
        for ob in &layout.objects {
            match clip.object_points() {
                Some(pts) => {
                    if pts.points_per_object != POINTS_PER_OBJECT || ob.index >= pts.num_objects {
                        return Err(contract_err(
                            MEMORY,
                            "clip object_points",
                            format!("{POINTS_PER_OBJECT} points for object {}", ob.index),
                            format!(
                                "{} objects × {} points",
                                pts.num_objects, pts.points_per_object
                            ),
                        ));
                    }
                    for p in pts.object(ob.index) {
                        static_part.extend(p.map(|x| x as f32));
                    }
                }
                None => static_part.extend(std::iter::repeat_n(0.0f32, 3 * POINTS_PER_OBJECT)),
            }
        }
    }
    Ok(ReferenceTable {
        frames: t_n,
        dim,
        table,
        static_part,
    })
}

/// A loaded (or freshly built) policy artifact.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyArtifact {
    pub contract: PolicyContract,
    /// The actor MLP: `policy` observation (normalized) → mean action `[23]`.
    pub actor: Mlp,
    /// The observation normalizer (present iff `contract.normalizer` is), over the `policy`
    /// observation `[observation.dim]`.
    pub norm: Option<RunningNorm>,
    pub reference: ReferenceTable,
    /// A student's world model (present iff `contract.student` is): the actor then reads
    /// `normalized observation ++ ẑ`.
    pub student: Option<crate::student::StudentNet>,
}

fn act_name(a: Activation) -> &'static str {
    match a {
        Activation::Elu => "elu",
        Activation::Identity => "identity",
    }
}

/// `eps` and `clip` of a normalizer (read back through its checkpoint form: `RunningNorm` keeps
/// them private).
pub fn norm_eps_clip(norm: &RunningNorm) -> (f64, Option<f32>) {
    let mut c = Checkpoint::new();
    norm.save(&mut c, "n").expect("fresh checkpoint");
    let cfg = c.get_f64("n.config", &[3]).expect("written above");
    (cfg[0], (!cfg[1].is_nan()).then_some(cfg[1] as f32))
}

impl PolicyArtifact {
    /// Builds an artifact for `task` from its clip, the actor and (optionally) the normalizer;
    /// validates it as [`PolicyArtifact::load`] would.
    pub fn build(
        task: &TaskDescription,
        clip: &MotionClip,
        actor: &Mlp,
        norm: Option<&RunningNorm>,
    ) -> Result<Self, ArtifactError> {
        let reference = build_reference_table(clip, &task.reference, &task.default_joint_pos)?;
        let a = Self::build_unchecked(task, actor, norm, reference);
        a.validate(MEMORY)?;
        Ok(a)
    }

    /// The artifact of [`PolicyArtifact::build`] before validation.
    fn build_unchecked(
        task: &TaskDescription,
        actor: &Mlp,
        norm: Option<&RunningNorm>,
        reference: ReferenceTable,
    ) -> Self {
        let terms = task.policy_terms();
        let dim = terms.iter().map(|t| t.size).sum();
        let reference_offset = terms.iter().take(PROPRIO_TERMS.len()).map(|t| t.size).sum();
        let layers = actor.layers();
        let contract = PolicyContract {
            format: ARTIFACT_FORMAT.into(),
            format_version: ARTIFACT_VERSION,
            task: task.task.clone(),
            control_hz: CONTROL_HZ,
            observation: ObservationSpec {
                group: "policy".into(),
                dim,
                terms,
                reference_offset,
            },
            history: HistorySpec {
                joint_pos_history: task.joint_pos_history.clone(),
                prev_actions: task.prev_actions,
                future_steps: task.reference.future_steps.clone(),
                history_ring: HISTORY_RING,
            },
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            action_joints: ACTION_JOINTS.to_vec(),
            action_mapping: task.action_mapping,
            action_scale: task.action_scale.to_vec(),
            default_joint_pos: task.default_joint_pos.to_vec(),
            kp: task.kp.to_vec(),
            kd: task.kd.to_vec(),
            network: NetworkSpec {
                sizes: actor.sizes(),
                hidden_activation: act_name(layers[0].activation).into(),
                output_activation: act_name(layers[layers.len() - 1].activation).into(),
            },
            normalizer: norm.map(|n| {
                let (eps, clip) = norm_eps_clip(n);
                NormalizerSpec { eps, clip }
            }),
            reference: ReferenceSpec {
                clip: task.clip.clone(),
                frames: reference.frames,
                dim: reference.dim,
                static_dim: reference.static_part.len(),
                keypoints: task
                    .reference
                    .keypoints
                    .iter()
                    .map(|&k| {
                        TRACKED_BODY_NAMES
                            .get(k)
                            .map_or(format!("body_{k}"), |s| s.to_string())
                    })
                    .collect(),
                objects: task.reference.objects.clone(),
            },
            student: None,
        };
        Self {
            contract,
            actor: actor.clone(),
            norm: norm.cloned(),
            reference,
            student: None,
        }
    }

    /// [`PolicyArtifact::build`] for a student: `actor` reads `normalized observation ++ ẑ`
    /// and `student` makes `ẑ` (see [`crate::student`]).
    pub fn build_student(
        task: &TaskDescription,
        clip: &MotionClip,
        actor: &Mlp,
        norm: Option<&RunningNorm>,
        student: crate::student::StudentNet,
    ) -> Result<Self, ArtifactError> {
        let reference = build_reference_table(clip, &task.reference, &task.default_joint_pos)?;
        let mut a = Self::build_unchecked(task, actor, norm, reference);
        a.contract.student = Some(student.spec.clone());
        a.student = Some(student);
        a.validate(MEMORY)?;
        Ok(a)
    }

    /// The policy observation size.
    pub fn policy_dim(&self) -> usize {
        self.contract.observation.dim
    }

    /// The artifact as a checkpoint (see the module docs for the tensors).
    pub fn to_checkpoint(&self) -> Result<Checkpoint, ArtifactError> {
        let nn = |source| ArtifactError::Nn {
            file: MEMORY.into(),
            source,
        };
        let mut c = Checkpoint::new();
        let json = serde_json::to_vec(&self.contract).map_err(|e| ArtifactError::Json {
            file: MEMORY.into(),
            message: e.to_string(),
        })?;
        let words: Vec<u64> = json
            .chunks(8)
            .map(|ch| {
                let mut b = [0u8; 8];
                b[..ch.len()].copy_from_slice(ch);
                u64::from_le_bytes(b)
            })
            .collect();
        c.put_u64("contract.json", &[words.len()], &words)
            .map_err(nn)?;
        c.put_u64("contract.json_bytes", &[1], &[json.len() as u64])
            .map_err(nn)?;
        self.actor.save(&mut c, "actor").map_err(nn)?;
        if let Some(n) = &self.norm {
            n.save(&mut c, "norm").map_err(nn)?;
        }
        let r = &self.reference;
        c.put_f32("reference.table", &[r.frames, r.dim], &r.table)
            .map_err(nn)?;
        c.put_f32("reference.static", &[r.static_part.len()], &r.static_part)
            .map_err(nn)?;
        if let Some(st) = &self.student {
            st.object.save(&mut c, "student.object").map_err(nn)?;
            st.privilege.save(&mut c, "student.privilege").map_err(nn)?;
            c.put_f32(
                "student.points",
                &[st.spec.num_objects, POINTS_PER_OBJECT, 3],
                &st.points,
            )
            .map_err(nn)?;
        }
        Ok(c)
    }

    /// Writes the artifact file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), ArtifactError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let c = self.to_checkpoint()?;
        std::fs::write(path, c.to_bytes()).map_err(|source| ArtifactError::Io { file, source })
    }

    /// Reads and validates an artifact file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ArtifactError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ArtifactError::Io {
            file: file.clone(),
            source,
        })?;
        let c = Checkpoint::from_bytes(&bytes).map_err(|source| ArtifactError::Nn {
            file: file.clone(),
            source,
        })?;
        Self::from_checkpoint(&c, &file)
    }

    /// Reads and validates an artifact from its checkpoint; `file` names it in errors.
    pub fn from_checkpoint(c: &Checkpoint, file: &str) -> Result<Self, ArtifactError> {
        let nn = |source| ArtifactError::Nn {
            file: file.into(),
            source,
        };
        let n = c.get_u64("contract.json_bytes", &[1]).map_err(nn)?[0] as usize;
        let words = c.get_u64("contract.json", &[n.div_ceil(8)]).map_err(nn)?;
        let mut json: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        json.truncate(n);
        let contract: PolicyContract =
            serde_json::from_slice(&json).map_err(|e| ArtifactError::Json {
                file: file.into(),
                message: e.to_string(),
            })?;
        // Version first: later checks may not apply to another format.
        if contract.format != ARTIFACT_FORMAT {
            return Err(contract_err(
                file,
                "format",
                format!("`{ARTIFACT_FORMAT}`"),
                format!("`{}`", contract.format),
            ));
        }
        if contract.format_version != ARTIFACT_VERSION {
            return Err(contract_err(
                file,
                "format_version",
                ARTIFACT_VERSION,
                contract.format_version,
            ));
        }
        let actor = Mlp::from_checkpoint(c, "actor").map_err(nn)?;
        let norm = match &contract.normalizer {
            Some(_) => {
                let mut n = RunningNorm::new(contract.observation.dim);
                n.load(c, "norm").map_err(nn)?;
                Some(n)
            }
            None => None,
        };
        let student = match &contract.student {
            Some(spec) => Some(crate::student::StudentNet {
                spec: spec.clone(),
                object: Mlp::from_checkpoint(c, "student.object").map_err(nn)?,
                privilege: Mlp::from_checkpoint(c, "student.privilege").map_err(nn)?,
                points: c
                    .get_f32("student.points", &[spec.num_objects, POINTS_PER_OBJECT, 3])
                    .map_err(nn)?
                    .to_vec(),
            }),
            None => None,
        };
        let rs = &contract.reference;
        let table = c
            .get_f32("reference.table", &[rs.frames, rs.dim])
            .map_err(nn)?
            .to_vec();
        let static_part = c
            .get_f32("reference.static", &[rs.static_dim])
            .map_err(nn)?
            .to_vec();
        let reference = ReferenceTable {
            frames: rs.frames,
            dim: rs.dim,
            table,
            static_part,
        };
        let a = Self {
            contract,
            actor,
            norm,
            reference,
            student,
        };
        a.validate(file)?;
        Ok(a)
    }

    /// Checks the contract against this build and against the tensors.
    pub fn validate(&self, file: &str) -> Result<(), ArtifactError> {
        let k = &self.contract;
        let bad = |field: &str, expected: String, found: String| {
            Err(contract_err(file, field, expected, found))
        };
        if k.format != ARTIFACT_FORMAT {
            return bad(
                "format",
                format!("`{ARTIFACT_FORMAT}`"),
                format!("`{}`", k.format),
            );
        }
        if k.format_version != ARTIFACT_VERSION {
            return bad(
                "format_version",
                ARTIFACT_VERSION.to_string(),
                k.format_version.to_string(),
            );
        }
        if k.control_hz != CONTROL_HZ {
            return bad(
                "control_hz",
                CONTROL_HZ.to_string(),
                k.control_hz.to_string(),
            );
        }
        if k.joint_names.len() != NUM_JOINTS
            || k.joint_names.iter().zip(JOINT_NAMES).any(|(a, b)| a != b)
        {
            let i = k
                .joint_names
                .iter()
                .zip(JOINT_NAMES)
                .position(|(a, b)| a != b)
                .unwrap_or(k.joint_names.len().min(NUM_JOINTS));
            return bad(
                "joint_names",
                format!("haic_core::robot::JOINT_NAMES ({NUM_JOINTS} joints, Unitree SDK order; entry {i} = `{}`)", JOINT_NAMES.get(i).unwrap_or(&"-")),
                format!("{} names, entry {i} = `{}`", k.joint_names.len(), k.joint_names.get(i).map_or("-", |s| s.as_str())),
            );
        }
        if k.action_joints != ACTION_JOINTS {
            return bad(
                "action_joints",
                format!("{ACTION_JOINTS:?}"),
                format!("{:?}", k.action_joints),
            );
        }
        let check_vec =
            |field: &str, v: &[f64], n: usize, positive: bool| -> Result<(), ArtifactError> {
                if v.len() != n {
                    return Err(contract_err(file, field, format!("{n} values"), v.len()));
                }
                if let Some((i, x)) = v
                    .iter()
                    .enumerate()
                    .find(|(_, x)| !x.is_finite() || (positive && **x < 0.0))
                {
                    return Err(contract_err(
                        file,
                        &format!("{field}[{i}]"),
                        if positive {
                            "a finite value ≥ 0"
                        } else {
                            "a finite value"
                        },
                        x,
                    ));
                }
                Ok(())
            };
        check_vec("action_scale", &k.action_scale, NUM_ACTIONS, true)?;
        check_vec("default_joint_pos", &k.default_joint_pos, NUM_JOINTS, false)?;
        check_vec("kp", &k.kp, NUM_JOINTS, true)?;
        check_vec("kd", &k.kd, NUM_JOINTS, true)?;
        // Observation layout.
        let o = &k.observation;
        if o.group != "policy" {
            return bad(
                "observation.group",
                "`policy`".into(),
                format!("`{}`", o.group),
            );
        }
        let h = &k.history;
        if h.history_ring != HISTORY_RING {
            return bad(
                "history.history_ring",
                HISTORY_RING.to_string(),
                h.history_ring.to_string(),
            );
        }
        let proprio = proprio_terms(h.joint_pos_history.len(), h.prev_actions);
        for (i, ObsTerm { name, size }) in proprio.iter().enumerate() {
            match o.terms.get(i) {
                Some(t) if t.name == *name && t.size == *size => {}
                t => {
                    return bad(
                        &format!("observation.terms[{i}]"),
                        format!("`{name}` of size {size}"),
                        t.map_or("nothing".into(), |t| {
                            format!("`{}` of size {}", t.name, t.size)
                        }),
                    )
                }
            }
        }
        let f = h.future_steps.len();
        let n_obj = k.reference.objects.len();
        let kp_n = k.reference.keypoints.len();
        let has_pc = o.terms.iter().any(|t| t.name.starts_with("point_cloud_"));
        let layout = ReferenceLayout {
            future_steps: h.future_steps.clone(),
            keypoints: vec![0; kp_n],
            objects: k.reference.objects.clone(),
            point_cloud: has_pc,
        };
        let expect_ref = layout.terms();
        let got_ref = &o.terms[PROPRIO_TERMS.len()..];
        if got_ref != &expect_ref[..] {
            let i = got_ref
                .iter()
                .zip(&expect_ref)
                .position(|(a, b)| a != b)
                .unwrap_or(got_ref.len().min(expect_ref.len()));
            return bad(
                &format!("observation.terms[{}]", PROPRIO_TERMS.len() + i),
                format!(
                    "the reference terms for {f} future steps, {kp_n} keypoints, {n_obj} objects{} (`{}`)",
                    if has_pc { " with point clouds" } else { "" },
                    expect_ref.get(i).map_or("end".into(), |t| format!("{} of size {}", t.name, t.size))
                ),
                got_ref.get(i).map_or("end".into(), |t| format!("`{}` of size {}", t.name, t.size)),
            );
        }
        let dim: usize = o.terms.iter().map(|t| t.size).sum();
        if dim != o.dim {
            return bad(
                "observation.dim",
                format!("{dim} (the sum of the term sizes)"),
                o.dim.to_string(),
            );
        }
        let off: usize = proprio.iter().map(|t| t.size).sum();
        if o.reference_offset != off {
            return bad(
                "observation.reference_offset",
                off.to_string(),
                o.reference_offset.to_string(),
            );
        }
        // Reference table.
        let r = &self.reference;
        let static_dim: usize = expect_ref
            .iter()
            .filter(|t| t.name.starts_with("point_cloud_"))
            .map(|t| t.size)
            .sum();
        if k.reference.static_dim != static_dim || r.static_part.len() != static_dim {
            return bad(
                "reference.static_dim",
                static_dim.to_string(),
                format!(
                    "{} (tensor {})",
                    k.reference.static_dim,
                    r.static_part.len()
                ),
            );
        }
        if k.reference.dim != dim - off - static_dim || r.dim != k.reference.dim {
            return bad(
                "reference.dim",
                format!(
                    "{} (policy dim − proprioception − static)",
                    dim - off - static_dim
                ),
                k.reference.dim.to_string(),
            );
        }
        if k.reference.frames == 0
            || r.frames != k.reference.frames
            || r.table.len() != r.frames * r.dim
        {
            return bad(
                "reference.frames",
                "≥ 1 and the table's rows".into(),
                format!("{} (table {} values)", k.reference.frames, r.table.len()),
            );
        }
        if let Some(i) = r
            .table
            .iter()
            .chain(&r.static_part)
            .position(|x| !x.is_finite())
        {
            return bad(
                "reference.table",
                "finite values".into(),
                format!("a non-finite value at flat index {i}"),
            );
        }
        // Network.
        let sizes = self.actor.sizes();
        if sizes != k.network.sizes {
            return bad(
                "network.sizes",
                format!("{sizes:?} (the actor tensors)"),
                format!("{:?}", k.network.sizes),
            );
        }
        let latent = k.student.as_ref().map_or(0, |s| s.latent_dim);
        if sizes[0] != o.dim + latent {
            let what = if latent > 0 {
                format!("{} (observation.dim + student.latent_dim)", o.dim + latent)
            } else {
                format!("{} (observation.dim)", o.dim)
            };
            return bad("network.sizes[0]", what, sizes[0].to_string());
        }
        match (&k.student, &self.student) {
            (None, None) => {}
            (Some(spec), Some(net)) => {
                if net.spec != *spec {
                    return bad(
                        "student",
                        format!("{spec:?} (the contract)"),
                        format!("{:?} (the networks' spec)", net.spec),
                    );
                }
                if let Err((field, expected, found)) = spec.check(o.dim, sizes[0]) {
                    return bad(&field, expected, found);
                }
                if net.object.sizes() != spec.object_sizes
                    || net.privilege.sizes() != spec.privilege_sizes
                {
                    return bad(
                        "student.object_sizes / privilege_sizes",
                        format!(
                            "{:?} / {:?} (the tensors)",
                            net.object.sizes(),
                            net.privilege.sizes()
                        ),
                        format!("{:?} / {:?}", spec.object_sizes, spec.privilege_sizes),
                    );
                }
                if net.points.len() != spec.num_objects * PROJECTED_DIM {
                    return bad(
                        "student.points",
                        format!("{} values", spec.num_objects * PROJECTED_DIM),
                        net.points.len().to_string(),
                    );
                }
                let finite = net
                    .object
                    .params
                    .values
                    .iter()
                    .chain(&net.privilege.params.values)
                    .chain(&net.points)
                    .all(|x| x.is_finite());
                if !finite {
                    return bad(
                        "student",
                        "finite weights and points".into(),
                        "a non-finite value".into(),
                    );
                }
            }
            (Some(_), None) => return bad("student", "student.* tensors".into(), "none".into()),
            (None, Some(_)) => {
                return bad(
                    "student",
                    "null (no student.* tensors)".into(),
                    "a student".into(),
                )
            }
        }
        if *sizes.last().unwrap() != NUM_ACTIONS {
            return bad(
                "network.sizes[-1]",
                NUM_ACTIONS.to_string(),
                sizes.last().unwrap().to_string(),
            );
        }
        let layers = self.actor.layers();
        for (l, layer) in layers.iter().enumerate() {
            let want = if l + 1 == layers.len() {
                &k.network.output_activation
            } else {
                &k.network.hidden_activation
            };
            if act_name(layer.activation) != want {
                return bad(
                    &format!("network activation of layer {l}"),
                    format!("`{want}`"),
                    format!("`{}`", act_name(layer.activation)),
                );
            }
        }
        if let Some(i) = self.actor.params.values.iter().position(|x| !x.is_finite()) {
            return bad(
                "actor",
                "finite weights".into(),
                format!("a non-finite value at parameter {i}"),
            );
        }
        // Normalizer.
        match (&k.normalizer, &self.norm) {
            (None, None) => {}
            (Some(spec), Some(n)) => {
                if n.dim() != o.dim {
                    return bad(
                        "norm.mean",
                        format!("{} values", o.dim),
                        n.dim().to_string(),
                    );
                }
                let (eps, clip) = norm_eps_clip(n);
                if eps != spec.eps || clip != spec.clip {
                    return bad(
                        "normalizer",
                        format!("eps {eps}, clip {clip:?} (the norm.config tensor)"),
                        format!("eps {}, clip {:?}", spec.eps, spec.clip),
                    );
                }
                if let Some(i) = n.mean().iter().chain(n.var()).position(|x| !x.is_finite()) {
                    return bad(
                        "norm.mean/norm.var",
                        "finite values".into(),
                        format!("a non-finite value at {i}"),
                    );
                }
            }
            (Some(_), None) => return bad("normalizer", "norm.* tensors".into(), "none".into()),
            (None, Some(_)) => {
                return bad(
                    "normalizer",
                    "null (no norm.* tensors)".into(),
                    "a normalizer".into(),
                )
            }
        }
        Ok(())
    }
}
