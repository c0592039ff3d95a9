//! The policy **contract** ([`PolicyContract`], versioned by [`CONTRACT_VERSION`]): everything
//! a consumer needs to run a policy (observation layout per group and term, joint order,
//! action mapping and scale, default pose, PD gains, control rate, network sizes), and the
//! checks that refuse a checkpoint whose contract differs from the current task's, naming the
//! first difference ([`PolicyContract::check_compatible`], [`PolicyContract::check_networks`]).

use haic_core::robot::{ACTION_JOINTS, DEFAULT_JOINT_POS, JOINT_NAMES, PD_GAINS};
use haic_env::obs::ObsLayout;
use haic_env::TaskSpec;
use serde::{Deserialize, Serialize};

use crate::algorithms::PpoConfig;
use crate::modules::ActorCritic;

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
    /// `policy`, `privileged`, `world_model` or (critic only, listed only when it has terms)
    /// `dynamics`.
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
    /// Groups concatenated into the critic input: `policy ++ privileged`, or with
    /// `[observation] dynamics_to_actor = false` `policy ++ privileged ++ dynamics`.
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
    /// The contract of a teacher (actor and critic read `policy ++ privileged`; the critic also
    /// `dynamics` when the task has it) on `spec`.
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
        haic_env::Feedforward {
            gravity: self.reference_gravity,
            grip_n: self.reference_grip_n,
            pregrasp_s: self.reference_pregrasp_s,
        }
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
        // The critic-only dynamics group (`dynamics_to_actor = false`); absent by default.
        let dynamics = !l.dynamics.is_empty();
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
            observation: {
                let mut o = vec![
                    group(&l.policy),
                    group(&l.privileged),
                    group(&l.world_model),
                ];
                if dynamics {
                    o.push(group(&l.dynamics));
                }
                o
            },
            actor_input: if actor_policy_only {
                vec!["policy".into()]
            } else {
                vec!["policy".into(), "privileged".into()]
            },
            critic_input: if dynamics {
                vec!["policy".into(), "privileged".into(), "dynamics".into()]
            } else {
                vec!["policy".into(), "privileged".into()]
            },
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            action_joints: ACTION_JOINTS.to_vec(),
            action_mapping: spec.action_map.mapping.as_str().to_string(),
            action_scale: spec.action_map.scale.to_vec(),
            default_joint_pos: DEFAULT_JOINT_POS.to_vec(),
            kp: PD_GAINS.iter().map(|g| g.kp).collect(),
            kd: PD_GAINS.iter().map(|g| g.kd).collect(),
            control_hz: haic_core::contract::CONTROL_HZ,
            actor_sizes: sizes(da, &cfg.actor_hidden, ACTION_JOINTS.len()),
            priv_encoder_sizes: encoder,
            critic_sizes: sizes(d + l.dynamics.dim(), &cfg.critic_hidden, 1),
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
            let has = |c: &[String]| c.iter().any(|g| g == "dynamics");
            let hint = if has(&self.critic_input) != has(&current.critic_input) {
                format!(
                    " (the checkpoint's critic {} the `dynamics` group, this task's {}: `[observation] dynamics_to_actor` differs)",
                    if has(&self.critic_input) { "reads" } else { "does not read" },
                    if has(&current.critic_input) { "does" } else { "does not" },
                )
            } else {
                String::new()
            };
            return Err(format!(
                "inputs differ: checkpoint actor {:?} / critic {:?}, this build {:?} / {:?}{hint}",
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
        assert!(
            e.contains("privileged encoder") && e.contains("asks for none"),
            "{e}"
        );
        let e = plain.check_compatible(&enc).unwrap_err();
        assert!(
            e.contains("has none") && e.contains(&format!("[{q}, 256, 256]")),
            "{e}"
        );
        let mut other = enc.clone();
        other.priv_encoder_sizes = Some(vec![q, 128, 64]);
        assert!(enc.check_compatible(&other).unwrap_err().contains("sizes"));
        // A deployable actor never has one.
        assert_eq!(
            PolicyContract::deployable(&spec, &cfg).priv_encoder_sizes,
            None
        );
        let mut v = serde_json::to_value(&plain).unwrap();
        assert!(
            v.get("priv_encoder_sizes").is_none(),
            "absent when none: old readers see no change"
        );
        v.as_object_mut().unwrap().remove("priv_encoder_sizes");
        let old: PolicyContract = serde_json::from_value(v).unwrap();
        assert_eq!(old, plain);
    }

    /// `dynamics_to_actor = false`: the critic reads a fourth group, `dynamics`, listed in the
    /// contract (the default contract lists three groups, as before); the actor loses the
    /// parameters' columns, the critic keeps its width, and a checkpoint of one layout is
    /// refused by the other naming the switch.
    #[test]
    fn dynamics_for_the_critic_only_is_a_critic_group_of_its_own() {
        let spec = TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
        let n_dyn = spec.dr.num_privileged();
        let a = contract();
        assert_eq!(a.observation.len(), 3);
        assert_eq!(a.critic_input, ["policy", "privileged"]);
        assert!(serde_json::to_string(&a)
            .unwrap()
            .find("\"dynamics\"")
            .is_none());
        let mut cfg = spec.cfg.clone();
        cfg.observation.dynamics_to_actor = false;
        let off = TaskSpec::new(&spec.name, cfg, (*spec.clip).clone()).unwrap();
        let b = PolicyContract::teacher(&off, &PpoConfig::default());
        assert_eq!(b.critic_input, ["policy", "privileged", "dynamics"]);
        assert_eq!(b.actor_input, ["policy", "privileged"]);
        assert_eq!(b.group("dynamics").unwrap().dim(), n_dyn);
        assert_eq!(b.critic_sizes[0], a.critic_sizes[0]);
        assert_eq!(b.actor_sizes[0], a.actor_sizes[0] - n_dyn);
        assert_eq!(b.actor_dim(), a.actor_dim() - n_dyn);
        assert!(b.check_compatible(&b).is_ok());
        for (x, y) in [(&a, &b), (&b, &a)] {
            let e = x.check_compatible(y).unwrap_err();
            assert!(
                e.contains("dynamics_to_actor") && e.contains("critic"),
                "{e}"
            );
        }
        let d = PolicyContract::deployable(&off, &PpoConfig::default());
        assert_eq!(d.critic_input, ["policy", "privileged", "dynamics"]);
        assert_eq!(d.actor_sizes[0], off.layout.policy.dim());
    }
}
