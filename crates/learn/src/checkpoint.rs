//! Training checkpoints and the policy **contract**.
//!
//! A checkpoint `<run>/checkpoints/ckpt_<iter:06>.bin` is one `haic_nn::Checkpoint` holding
//! * `ac.actor.*`, `ac.critic.*` (MLPs), `ac.dist.log_std`, `ac.norm_actor.*`, `ac.norm_critic.*`
//!   (running normalizers), `ac.normalize`; with the privileged encoder also
//!   `ac.priv_encoder.*` (its MLP) and `ac.priv_encoder.split` (u64 `[1]`, the `policy` width);
//! * `adam.*` (moments, step, lr — the adapted learning rate — and betas), groups in the order
//!   actor, log σ, critic (, encoder);
//! * `train.counters` (u64 `[3]`: iteration, env steps, seed);
//! * `meta.json` (u64 `[⌈len/8⌉]`, the UTF-8 bytes of [`CheckpointMeta`] packed little-endian
//!   8 per word) and `meta.json_len` (u64 `[1]`, byte count).
//!
//! The same JSON is written beside it as `ckpt_<iter:06>.json` for people and tools. Both files
//! are written atomically and durably (temporary file, fsync, rename, fsync of the folder).
//!
//! **Resume.** The learner's random stream (action noise, mini-batch permutation) is re-seeded
//! every iteration from `(seed, iteration)`, so `seed` and the iteration counter *are* its state.
//! Everything else a run carries across iterations is saved too: the run's own settings
//! (`meta.json`'s `run`, [`crate::run_settings::RunSettings`]) and, as `resume.state` /
//! `resume.state_len` (bytes packed like `meta.json`), every env between two steps, the rollout's
//! per-env step counters and stage 1's or 2's per-env state ([`crate::resume_state`]). A resumed
//! run therefore writes the log of the run that was never stopped, bit for bit but for the
//! timings. Files are written atomically and durably (`haic_nn::write_durable`), and opening a
//! run folder takes the newest checkpoint that reads back whole ([`LoadedCheckpoint::skipped`]).
//!
//! The [`PolicyContract`] records everything a consumer needs to run the policy (observation
//! layout, joint order, action mapping and scale, default pose, PD gains, control rate, network
//! sizes); loading for a task whose contract differs is refused with the first difference named.

use std::path::{Path, PathBuf};

use haic_core::robot::{ACTION_JOINTS, DEFAULT_JOINT_POS, JOINT_NAMES, PD_GAINS};
use haic_env::obs::ObsLayout;
use haic_env::{TaskConfig, TaskSpec};
use haic_nn::Checkpoint;
use serde::{Deserialize, Serialize};

use crate::algorithms::{Ppo, PpoConfig};
use crate::modules::ActorCritic;
use crate::LearnError;

/// Version of [`PolicyContract`] (bump on any change of meaning).
pub const CONTRACT_VERSION: u32 = 1;

/// One observation term.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TermContract {
    /// Term name (`haic_env::obs`).
    pub name: String,
    /// Number of values.
    pub size: usize,
}

/// One observation group.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct GroupContract {
    /// `policy`, `privileged` or `world_model`.
    pub name: String,
    /// Terms in order.
    pub terms: Vec<TermContract>,
}

impl GroupContract {
    /// Total size.
    pub fn dim(&self) -> usize {
        self.terms.iter().map(|t| t.size).sum()
    }
}

/// What a policy expects of its environment and produces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyContract {
    /// [`CONTRACT_VERSION`].
    pub format_version: u32,
    /// Task the policy was trained on.
    pub task: String,
    /// Observation groups and their terms.
    pub observation: Vec<GroupContract>,
    /// Groups concatenated (per row, in order) into the actor input.
    pub actor_input: Vec<String>,
    /// Groups concatenated into the critic input.
    pub critic_input: Vec<String>,
    /// Canonical joint order `[29]` (`haic_core::robot::JOINT_NAMES`).
    pub joint_names: Vec<String>,
    /// Canonical index of each action dimension `[23]`.
    pub action_joints: Vec<usize>,
    /// `default_offset` (target = default + scale·a) or `residual` (target = q + scale·a).
    pub action_mapping: String,
    /// rad per unit action, action order `[23]`.
    pub action_scale: Vec<f64>,
    /// Default joint positions, rad, canonical order `[29]`.
    pub default_joint_pos: Vec<f64>,
    /// PD stiffness, N·m/rad, canonical order `[29]`.
    pub kp: Vec<f64>,
    /// PD damping, N·m·s/rad, canonical order `[29]`.
    pub kd: Vec<f64>,
    /// Policy rate, Hz.
    pub control_hz: f64,
    /// Actor MLP sizes `[in, hidden…, 23]` (ELU hidden, linear output = action mean); with a
    /// privileged encoder `in` = `policy` width + latent.
    pub actor_sizes: Vec<usize>,
    /// The privileged encoder's sizes `[privileged width, hidden…, latent]` (ELU hidden, linear
    /// output `priv_feature`): it reads the `privileged` slice of the actor input, and the actor
    /// MLP reads `policy ++ priv_feature`. Absent = no encoder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub priv_encoder_sizes: Option<Vec<usize>>,
    /// Critic MLP sizes `[in, hidden…, 1]`.
    pub critic_sizes: Vec<usize>,
    /// Hidden activation.
    pub activation: String,
    /// The action is the reference action (`haic_env::Env::reference_action`, the clip's next
    /// joint positions in action units) plus the actor's output: a residual stage-1 teacher.
    /// Absent = false.
    #[serde(default)]
    pub residual_actions: bool,
    /// A residual teacher whose reference action also carries the upper body's gravity
    /// compensation (`haic_env::Env::gravity_action`; `haic train --gravity-ff on`). Absent =
    /// false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reference_gravity: bool,
    /// A residual teacher whose reference action also carries the grip feedforward of this many
    /// newtons per hand in labelled contact (`haic_env::Env::grip_action`; `haic train --grip-ff
    /// N`). Absent = 0 (off).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub reference_grip_n: f64,
    /// With `reference_grip_n`: the pre-grasp opening window, s (`haic_env::Env::pregrasp_action`;
    /// `haic train --pregrasp S`). Absent = 0 (off).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub reference_pregrasp_s: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn group(g: &haic_env::obs::ObsGroup) -> GroupContract {
    GroupContract {
        name: g.name.to_string(),
        terms: g
            .terms
            .iter()
            .map(|t| TermContract {
                name: t.name.clone(),
                size: t.size,
            })
            .collect(),
    }
}

impl PolicyContract {
    /// The contract of a teacher (actor and critic read `policy ++ privileged`) on `spec`.
    pub fn teacher(spec: &TaskSpec, cfg: &PpoConfig) -> Self {
        Self::new(spec, cfg, false)
    }

    /// The contract of a deployable (asymmetric) policy: the actor reads `policy` alone, the
    /// critic `policy ++ privileged`.
    pub fn deployable(spec: &TaskSpec, cfg: &PpoConfig) -> Self {
        Self::new(spec, cfg, true)
    }

    /// The contract for a checkpoint's recorded actor input (`["policy"]` → deployable, else teacher).
    pub fn like(recorded: &PolicyContract, spec: &TaskSpec, cfg: &PpoConfig) -> Self {
        let mut c = Self::new(spec, cfg, recorded.actor_input == ["policy"]);
        c.residual_actions = recorded.residual_actions;
        c.set_feedforward(recorded.feedforward());
        c
    }

    /// The feedforward terms the action base carries besides the reference (residual teachers).
    pub fn feedforward(&self) -> haic_env::Feedforward {
        haic_env::Feedforward { gravity: self.reference_gravity, grip_n: self.reference_grip_n, pregrasp_s: self.reference_pregrasp_s }
    }

    /// Records `ff` as the action base's feedforward terms (the inverse of
    /// [`PolicyContract::feedforward`]).
    pub fn set_feedforward(&mut self, ff: haic_env::Feedforward) {
        self.reference_gravity = ff.gravity;
        self.reference_grip_n = ff.grip_n;
        self.reference_pregrasp_s = ff.pregrasp_s;
    }

    fn new(spec: &TaskSpec, cfg: &PpoConfig, actor_policy_only: bool) -> Self {
        let l: &ObsLayout = &spec.layout;
        let d = l.policy.dim() + l.privileged.dim();
        let sizes = |i: usize, h: &[usize], o: usize| [&[i][..], h, &[o][..]].concat();
        let encoder = cfg
            .priv_encoder
            .as_ref()
            .filter(|_| !actor_policy_only)
            .map(|e| sizes(l.privileged.dim(), &e.hidden, e.latent));
        let da = match (&encoder, actor_policy_only) {
            (Some(e), _) => l.policy.dim() + e[e.len() - 1],
            (None, true) => l.policy.dim(),
            (None, false) => d,
        };
        PolicyContract {
            format_version: CONTRACT_VERSION,
            task: spec.name.clone(),
            observation: vec![
                group(&l.policy),
                group(&l.privileged),
                group(&l.world_model),
            ],
            actor_input: if actor_policy_only { vec!["policy".into()] } else { vec!["policy".into(), "privileged".into()] },
            critic_input: vec!["policy".into(), "privileged".into()],
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            action_joints: ACTION_JOINTS.to_vec(),
            action_mapping: spec.action_map.mapping.as_str().to_string(),
            action_scale: spec.action_map.scale.to_vec(),
            default_joint_pos: DEFAULT_JOINT_POS.to_vec(),
            kp: PD_GAINS.iter().map(|g| g.kp).collect(),
            kd: PD_GAINS.iter().map(|g| g.kd).collect(),
            control_hz: haic_env::spec::CONTROL_HZ,
            actor_sizes: sizes(da, &cfg.actor_hidden, ACTION_JOINTS.len()),
            priv_encoder_sizes: encoder,
            critic_sizes: sizes(d, &cfg.critic_hidden, 1),
            activation: "elu".into(),
            residual_actions: false,
            reference_gravity: false,
            reference_grip_n: 0.0,
            reference_pregrasp_s: 0.0,
        }
    }

    /// A group by name.
    pub fn group(&self, name: &str) -> Option<&GroupContract> {
        self.observation.iter().find(|g| g.name == name)
    }

    /// Actor input size (sum of the actor's groups).
    pub fn actor_dim(&self) -> usize {
        self.actor_input
            .iter()
            .filter_map(|g| self.group(g))
            .map(|g| g.dim())
            .sum()
    }

    /// Checks that a policy with this (the checkpoint's) contract can run where `current` holds.
    /// Compares the groups the actor and critic read term by term, then joints, actions, pose,
    /// gains and rate. The task name may differ.
    ///
    /// # Errors
    /// A message naming the first difference, e.g.
    /// ``observation group `policy`, term 5: checkpoint has `prev_actions` (23 values), this task has `prev_actions` (46 values)``.
    pub fn check_compatible(&self, current: &PolicyContract) -> Result<(), String> {
        if self.format_version != current.format_version {
            return Err(format!(
                "contract format version {} (this build reads {})",
                self.format_version, current.format_version
            ));
        }
        if self.actor_input != current.actor_input || self.critic_input != current.critic_input {
            return Err(format!(
                "inputs differ: checkpoint actor {:?} / critic {:?}, this build {:?} / {:?}",
                self.actor_input, self.critic_input, current.actor_input, current.critic_input
            ));
        }
        let mut names: Vec<&String> = self.actor_input.iter().chain(&self.critic_input).collect();
        names.dedup();
        for name in names {
            let (a, b) = match (self.group(name), current.group(name)) {
                (Some(a), Some(b)) => (a, b),
                _ => return Err(format!("observation group `{name}` missing")),
            };
            let n = a.terms.len().max(b.terms.len());
            for k in 0..n {
                match (a.terms.get(k), b.terms.get(k)) {
                    (Some(x), Some(y)) if x == y => {}
                    (Some(x), Some(y)) => {
                        return Err(format!(
                            "observation group `{name}`, term {k}: checkpoint has `{}` ({} values), this task has `{}` ({} values)",
                            x.name, x.size, y.name, y.size
                        ))
                    }
                    (Some(x), None) => {
                        return Err(format!(
                            "observation group `{name}`, term {k}: checkpoint has `{}` ({} values), this task has no such term",
                            x.name, x.size
                        ))
                    }
                    (None, Some(y)) => {
                        return Err(format!(
                            "observation group `{name}`, term {k}: this task has `{}` ({} values), the checkpoint has no such term",
                            y.name, y.size
                        ))
                    }
                    (None, None) => unreachable!(),
                }
            }
        }
        if self.joint_names != current.joint_names {
            return Err(format!(
                "joint order differs: checkpoint {:?}, this build {:?}",
                self.joint_names, current.joint_names
            ));
        }
        if self.action_joints != current.action_joints {
            return Err(format!(
                "action joints differ: checkpoint {:?}, this build {:?}",
                self.action_joints, current.action_joints
            ));
        }
        if self.action_mapping != current.action_mapping {
            return Err(format!(
                "action mapping: checkpoint `{}`, this task `{}`",
                self.action_mapping, current.action_mapping
            ));
        }
        let vec_eq = |a: &[f64], b: &[f64]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, y)| (x - y).abs() <= 1e-9 * (1.0 + y.abs()))
        };
        for (what, a, b) in [
            ("action scale", &self.action_scale, &current.action_scale),
            (
                "default joint positions",
                &self.default_joint_pos,
                &current.default_joint_pos,
            ),
            ("PD stiffness kp", &self.kp, &current.kp),
            ("PD damping kd", &self.kd, &current.kd),
        ] {
            if !vec_eq(a, b) {
                let i = (0..a.len().max(b.len()))
                    .find(|&i| a.get(i) != b.get(i))
                    .unwrap_or(0);
                return Err(format!(
                    "{what} differs at index {i}: checkpoint {:?}, this task {:?}",
                    a.get(i),
                    b.get(i)
                ));
            }
        }
        if (self.control_hz - current.control_hz).abs() > 1e-9 {
            return Err(format!(
                "control rate: checkpoint {} Hz, this build {} Hz",
                self.control_hz, current.control_hz
            ));
        }
        match (&self.priv_encoder_sizes, &current.priv_encoder_sizes) {
            (None, None) => {}
            (Some(a), Some(b)) if a == b => {}
            (None, Some(b)) => {
                return Err(format!(
                    "privileged encoder: the checkpoint's actor has none, this run asks for one of sizes {b:?}"
                ))
            }
            (Some(a), None) => {
                return Err(format!(
                    "privileged encoder: the checkpoint's actor has one of sizes {a:?}, this run asks for none"
                ))
            }
            (Some(a), Some(b)) => {
                return Err(format!(
                    "privileged encoder sizes: checkpoint {a:?}, this run {b:?}"
                ))
            }
        }
        if self.actor_sizes[0] != current.actor_sizes[0]
            || self.critic_sizes[0] != current.critic_sizes[0]
        {
            return Err(format!(
                "network input sizes: checkpoint actor {} / critic {}, this task {} / {}",
                self.actor_sizes[0],
                self.critic_sizes[0],
                current.actor_sizes[0],
                current.critic_sizes[0]
            ));
        }
        Ok(())
    }

    /// Checks that loaded networks have the sizes this contract records: the actor MLP, the
    /// privileged encoder (present or absent) and the critic.
    ///
    /// # Errors
    /// A message naming the network and both size lists.
    pub fn check_networks(&self, ac: &ActorCritic) -> Result<(), String> {
        let actor = ac.actor.mlp.sizes();
        let encoder = ac.actor.encoder_sizes();
        let critic = ac.critic.sizes();
        if encoder != self.priv_encoder_sizes {
            return Err(format!(
                "privileged encoder: the checkpoint's tensors have {}, its contract records {}",
                encoder.map_or("none".into(), |e| format!("sizes {e:?}")),
                self.priv_encoder_sizes
                    .as_ref()
                    .map_or("none".into(), |e| format!("sizes {e:?}"))
            ));
        }
        if actor != self.actor_sizes {
            return Err(format!(
                "actor MLP: the checkpoint's tensors have sizes {actor:?}, its contract records {:?}",
                self.actor_sizes
            ));
        }
        if critic != self.critic_sizes {
            return Err(format!(
                "critic MLP: the checkpoint's tensors have sizes {critic:?}, its contract records {:?}",
                self.critic_sizes
            ));
        }
        Ok(())
    }
}

/// Training counters stored with a checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    /// Completed PPO iterations.
    pub iteration: u64,
    /// Environment steps so far (`iterations × steps_per_env × num_envs`, summed over runs).
    pub env_steps: u64,
    /// The run seed.
    pub seed: u64,
    /// Environments of the run that wrote this checkpoint.
    pub num_envs: usize,
    /// Wall-clock seconds of training so far (all runs).
    pub wall_s: f64,
    /// The adaptive start sampler's EMAs: failures then exposure per 1 s bin (empty = not used).
    #[serde(default)]
    pub start_failures: Vec<f64>,
}

/// The JSON document inside and beside every checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointMeta {
    /// What the policy expects and produces.
    pub contract: PolicyContract,
    /// The fully resolved task configuration.
    pub task_config: TaskConfig,
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// Counters.
    pub state: TrainState,
    /// Crate version that wrote it.
    pub writer: String,
    /// Stage 1 (world model and student distilled next to the teacher): its configuration;
    /// the checkpoint then also holds `wm.*` and `student.*` ([`crate::stage1::Stage1::save`]).
    /// Absent for a teacher-only run (older checkpoints load unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage1: Option<crate::stage1::Stage1Config>,
    /// Stage 2 (the student under PPO through the EMA world model): its configuration; the
    /// checkpoint's `ac.*` is then the student, with `wm.*`, `teacher.*` and `s2.policy_norm.*`
    /// ([`crate::stage2::Stage2::save`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage2: Option<crate::stage2::Stage2Config>,
    /// The run's own settings (envs, cadences, start sampling, its resumes): what a resume
    /// continues with ([`crate::run_settings`]). Absent in checkpoints written before resumes
    /// kept them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<crate::run_settings::RunSettings>,
}

/// Writes `bytes` to `path` atomically and durably ([`haic_nn::write_durable`]: a temporary
/// file beside it, synced, renamed over `path`, and the folder synced).
///
/// # Errors
/// [`LearnError::Io`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), LearnError> {
    haic_nn::write_durable(path, bytes).map_err(LearnError::io(path))
}

/// Puts `bytes` into `ck` as `name` (u64 `[⌈len/8⌉]`, 8 bytes a word, little-endian) and
/// `<name>_len` (u64 `[1]`, the byte count): how `meta.json` and `resume.state` travel.
///
/// # Errors
/// A name already in `ck`.
pub(crate) fn put_bytes(ck: &mut Checkpoint, name: &str, bytes: &[u8]) -> Result<(), LearnError> {
    let words = pack_bytes(bytes);
    ck.put_u64(name, &[words.len()], &words)?;
    ck.put_u64(&format!("{name}_len"), &[1], &[bytes.len() as u64])?;
    Ok(())
}

/// The bytes [`put_bytes`] stored as `name`.
///
/// # Errors
/// Missing or mis-shaped tensors.
pub(crate) fn get_bytes(ck: &Checkpoint, name: &str) -> Result<Vec<u8>, LearnError> {
    let n = ck.get_u64(&format!("{name}_len"), &[1])?[0] as usize;
    let words = ck.get_u64(name, &[n.div_ceil(8)])?;
    Ok(unpack_bytes(words, n))
}

fn pack_bytes(b: &[u8]) -> Vec<u64> {
    b.chunks(8)
        .map(|c| {
            let mut w = [0u8; 8];
            w[..c.len()].copy_from_slice(c);
            u64::from_le_bytes(w)
        })
        .collect()
}

fn unpack_bytes(words: &[u64], len: usize) -> Vec<u8> {
    let mut out: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    out.truncate(len);
    out
}

/// `<dir>/ckpt_<iter:06>.bin`.
pub fn checkpoint_path(ckpt_dir: &Path, iteration: u64) -> PathBuf {
    ckpt_dir.join(format!("ckpt_{iteration:06}.bin"))
}

/// Saves the learner and its metadata to `ckpt_dir/ckpt_<iter>.bin` + `.json` (atomically);
/// returns the `.bin` path.
///
/// # Errors
/// I/O or serialization failures.
pub fn save_checkpoint(
    ckpt_dir: &Path,
    ppo: &Ppo,
    meta: &CheckpointMeta,
) -> Result<PathBuf, LearnError> {
    save_checkpoint_with(ckpt_dir, ppo, meta, &|_| Ok(()))
}

/// As [`save_checkpoint`], with more tensors written by `extra` (the stage-1 learners).
///
/// # Errors
/// I/O or serialization failures; duplicate tensor names from `extra`.
pub fn save_checkpoint_with(
    ckpt_dir: &Path,
    ppo: &Ppo,
    meta: &CheckpointMeta,
    extra: &dyn Fn(&mut Checkpoint) -> Result<(), LearnError>,
) -> Result<PathBuf, LearnError> {
    std::fs::create_dir_all(ckpt_dir).map_err(LearnError::io(ckpt_dir))?;
    let json = serde_json::to_string_pretty(meta).map_err(|e| LearnError::Format {
        what: "checkpoint metadata".into(),
        message: e.to_string(),
    })?;
    let mut ck = Checkpoint::new();
    ppo.save(&mut ck)?;
    extra(&mut ck)?;
    let s = &meta.state;
    ck.put_u64("train.counters", &[3], &[s.iteration, s.env_steps, s.seed])?;
    put_bytes(&mut ck, "meta.json", json.as_bytes())?;
    let path = checkpoint_path(ckpt_dir, s.iteration);
    ck.save_file(&path)?;
    write_atomic(&path.with_extension("json"), json.as_bytes())?;
    Ok(path)
}

/// A checkpoint read back.
#[derive(Clone, Debug)]
pub struct LoadedCheckpoint {
    /// The file.
    pub path: PathBuf,
    /// Its tensors.
    pub ckpt: Checkpoint,
    /// Its metadata.
    pub meta: CheckpointMeta,
    /// Newer checkpoints of the folder that did not read back whole (a file cut short by a
    /// crash, say), each with its error: [`LoadedCheckpoint::open`] of a folder skipped them.
    pub skipped: Vec<String>,
}

impl LoadedCheckpoint {
    /// Reads a `.bin` checkpoint, or the latest one of a run folder (`DIR/checkpoints/`) or of a
    /// checkpoints folder.
    ///
    /// # Errors
    /// Missing files, corrupt checkpoints, malformed metadata.
    pub fn open(path: &Path) -> Result<Self, LearnError> {
        if !path.is_dir() {
            return Self::open_file(path);
        }
        let dir = if path.join("checkpoints").is_dir() { path.join("checkpoints") } else { path.to_path_buf() };
        // The newest checkpoint that reads back whole; newer ones that do not are skipped, named.
        let all = list_checkpoints(&dir)?;
        let mut skipped = Vec::new();
        for (_, file) in all.iter().rev() {
            match Self::open_file(file) {
                Ok(mut lc) => {
                    lc.skipped = skipped;
                    return Ok(lc);
                }
                Err(e) => skipped.push(format!("skipped {}: {e}", file.display())),
            }
        }
        match skipped.pop() {
            None => Err(LearnError::NoCheckpoint(dir)),
            Some(last) => Err(LearnError::Format { what: dir.display().to_string(), message: format!("no checkpoint reads back whole ({last})") }),
        }
    }

    /// Reads one `.bin` checkpoint file.
    ///
    /// # Errors
    /// Missing file, corrupt checkpoint, malformed metadata.
    pub fn open_file(file: &Path) -> Result<Self, LearnError> {
        let file = file.to_path_buf();
        let ckpt = Checkpoint::load_file(&file)?;
        let bytes = get_bytes(&ckpt, "meta.json")?;
        let meta: CheckpointMeta =
            serde_json::from_slice(&bytes).map_err(|e| LearnError::Format {
                what: format!("{}: metadata", file.display()),
                message: e.to_string(),
            })?;
        let c = ckpt.get_u64("train.counters", &[3])?;
        if c[0] != meta.state.iteration || c[1] != meta.state.env_steps {
            return Err(LearnError::Contract {
                path: file.clone(),
                message: format!(
                    "counters {:?} disagree with the metadata (iteration {}, env steps {})",
                    c, meta.state.iteration, meta.state.env_steps
                ),
            });
        }
        Ok(LoadedCheckpoint {
            path: file,
            ckpt,
            meta,
            skipped: Vec::new(),
        })
    }

    /// Refuses the checkpoint unless its contract fits `current` (message names the difference).
    ///
    /// # Errors
    /// [`LearnError::Contract`].
    pub fn check(&self, current: &PolicyContract) -> Result<(), LearnError> {
        self.meta
            .contract
            .check_compatible(current)
            .map_err(|message| LearnError::Contract {
                path: self.path.clone(),
                message: format!("does not fit task `{}`: {message}", current.task),
            })
    }

    /// Refuses networks whose sizes differ from what the checkpoint's contract records
    /// ([`PolicyContract::check_networks`]).
    ///
    /// # Errors
    /// [`LearnError::Contract`] naming the network.
    pub fn check_networks(&self, ac: &ActorCritic) -> Result<(), LearnError> {
        self.meta
            .contract
            .check_networks(ac)
            .map_err(|message| LearnError::Contract {
                path: self.path.clone(),
                message,
            })
    }

    /// The learner (networks, normalizers, Adam with its adapted lr), checked against the
    /// contract's network sizes.
    ///
    /// # Errors
    /// Missing or mis-shaped tensors; networks that differ from the contract.
    pub fn learner(&self, threads: usize) -> Result<Ppo, LearnError> {
        let ppo = Ppo::load(self.meta.ppo.clone(), &self.ckpt, threads)?;
        self.check_networks(&ppo.ac)?;
        Ok(ppo)
    }
}

/// The checkpoint with the highest iteration in `dir` (`ckpt_<n>.bin`), if any.
///
/// # Errors
/// Unreadable folder.
pub fn latest_checkpoint(dir: &Path) -> Result<Option<(u64, PathBuf)>, LearnError> {
    Ok(list_checkpoints(dir)?.pop())
}

/// All `ckpt_<n>.bin` in `dir`, by iteration (empty if `dir` does not exist).
///
/// # Errors
/// Unreadable folder.
pub fn list_checkpoints(dir: &Path) -> Result<Vec<(u64, PathBuf)>, LearnError> {
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).map_err(LearnError::io(dir))? {
        let e = e.map_err(LearnError::io(dir))?;
        let name = e.file_name().to_string_lossy().to_string();
        if let Some(n) = name
            .strip_prefix("ckpt_")
            .and_then(|s| s.strip_suffix(".bin"))
            .and_then(|s| s.parse::<u64>().ok())
        {
            out.push((n, e.path()));
        }
    }
    out.sort();
    Ok(out)
}

/// Serializes any `Serialize` value as TOML text (tables, arrays, strings, numbers, booleans;
/// `null`s are left out since TOML has none). Used for the run folder's `config.toml`.
pub fn to_toml_string<T: Serialize>(value: &T) -> Result<String, LearnError> {
    let v = serde_json::to_value(value).map_err(|e| LearnError::Format {
        what: "config".into(),
        message: e.to_string(),
    })?;
    let mut out = String::new();
    match &v {
        serde_json::Value::Object(m) => write_table(&mut out, &[], m),
        other => {
            return Err(LearnError::Format {
                what: "config".into(),
                message: format!("not a table: {other}"),
            })
        }
    }
    Ok(out)
}

fn toml_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        serde_json::Value::String(k.to_string()).to_string()
    }
}

fn toml_inline(v: &serde_json::Value) -> Option<String> {
    use serde_json::Value as V;
    Some(match v {
        V::Null => return None,
        V::Bool(b) => b.to_string(),
        V::Number(n) => {
            if n.is_f64() {
                let f = n.as_f64().unwrap_or(0.0);
                if f.fract() == 0.0 && f.abs() < 1e15 {
                    format!("{f:.1}")
                } else if f.fract() == 0.0 {
                    format!("{f:e}")
                } else {
                    format!("{f}")
                }
            } else {
                n.to_string()
            }
        }
        V::String(s) => V::String(s.clone()).to_string(),
        V::Array(a) => format!(
            "[{}]",
            a.iter()
                .filter_map(toml_inline)
                .collect::<Vec<_>>()
                .join(", ")
        ),
        V::Object(m) => format!(
            "{{ {} }}",
            m.iter()
                .filter_map(|(k, v)| toml_inline(v).map(|s| format!("{} = {s}", toml_key(k))))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

fn write_table(out: &mut String, path: &[String], m: &serde_json::Map<String, serde_json::Value>) {
    for (k, v) in m {
        if !v.is_object() {
            if let Some(s) = toml_inline(v) {
                out.push_str(&format!("{} = {s}\n", toml_key(k)));
            }
        }
    }
    for (k, v) in m {
        if let serde_json::Value::Object(sub) = v {
            let mut p = path.to_vec();
            p.push(toml_key(k));
            out.push_str(&format!("\n[{}]\n", p.join(".")));
            write_table(out, &p, sub);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contract() -> PolicyContract {
        let spec = TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
        PolicyContract::teacher(&spec, &PpoConfig::default())
    }

    #[test]
    fn a_changed_term_is_refused_with_its_name() {
        let a = contract();
        assert!(a.check_compatible(&a).is_ok());
        let mut b = a.clone();
        let g = b
            .observation
            .iter_mut()
            .find(|g| g.name == "policy")
            .unwrap();
        let k = g.terms.iter().position(|t| t.name == "joint_vel").unwrap();
        g.terms[k].size += 29;
        let err = a.check_compatible(&b).unwrap_err();
        assert!(
            err.contains("joint_vel")
                && err.contains(&format!("term {k}"))
                && err.contains("policy"),
            "{err}"
        );
        let mut c = a.clone();
        c.observation[1].terms.pop();
        let err = a.check_compatible(&c).unwrap_err();
        assert!(
            err.contains("privileged") && err.contains("dynamics_params"),
            "{err}"
        );
        let mut d = a.clone();
        d.kp[3] += 1.0;
        assert!(a.check_compatible(&d).unwrap_err().contains("kp"));
        // The world-model group is not read by the teacher: a change there is fine.
        let mut e = a.clone();
        e.observation[2].terms.clear();
        assert!(a.check_compatible(&e).is_ok());
    }

    /// The encoder's sizes are part of the contract: a checkpoint with one does not fit a run
    /// without (or with other sizes), the message says which; a contract written before
    /// encoders existed parses as "none" and fits a plain run.
    #[test]
    fn the_privileged_encoder_is_part_of_the_contract() {
        let spec = TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
        let (p, q) = (spec.layout.policy.dim(), spec.layout.privileged.dim());
        let plain = contract();
        let cfg = PpoConfig {
            priv_encoder: Some(crate::modules::EncoderConfig::default()),
            ..PpoConfig::default()
        };
        let enc = PolicyContract::teacher(&spec, &cfg);
        assert_eq!(enc.priv_encoder_sizes, Some(vec![q, 256, 256]));
        assert_eq!(enc.actor_sizes[0], p + 256);
        assert_eq!(plain.actor_sizes[0], p + q);
        assert!(enc.check_compatible(&enc).is_ok());
        let e = enc.check_compatible(&plain).unwrap_err();
        assert!(e.contains("privileged encoder") && e.contains("asks for none"), "{e}");
        let e = plain.check_compatible(&enc).unwrap_err();
        assert!(e.contains("has none") && e.contains(&format!("[{q}, 256, 256]")), "{e}");
        let mut other = enc.clone();
        other.priv_encoder_sizes = Some(vec![q, 128, 64]);
        assert!(enc.check_compatible(&other).unwrap_err().contains("sizes"));
        // A deployable actor never has one.
        assert_eq!(PolicyContract::deployable(&spec, &cfg).priv_encoder_sizes, None);
        let mut v = serde_json::to_value(&plain).unwrap();
        assert!(v.get("priv_encoder_sizes").is_none(), "absent when none: old readers see no change");
        v.as_object_mut().unwrap().remove("priv_encoder_sizes");
        let old: PolicyContract = serde_json::from_value(v).unwrap();
        assert_eq!(old, plain);
    }

    #[test]
    fn toml_emitter_round_trips_a_task_config() {
        let cfg = haic_env::builtin_task("default").unwrap();
        let text = to_toml_string(&cfg).unwrap();
        let back: TaskConfig = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, cfg);
    }

    #[test]
    fn byte_packing_round_trips() {
        for n in [0usize, 1, 7, 8, 9, 100] {
            let b: Vec<u8> = (0..n).map(|i| (i * 37 % 251) as u8).collect();
            assert_eq!(unpack_bytes(&pack_bytes(&b), n), b);
        }
    }
}
