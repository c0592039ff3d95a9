//! The student's world model on the robot: the (EMA) object adapter, the geometric projection and
//! the (EMA) privilege adapter that turn the normalized `policy` observation into the latent `ẑ`
//! the student's actor reads next to it (paper Eq. 1–2; trained in `haic_learn::world_model`).
//!
//! ```text
//! p̃ [P] ─► object adapter ─► ŝ [21·O]  (per object: p̂ 3, 6D rotation 6, v̂ 3, ω̂ 3, â 3, α̂ 3; root frame)
//! ŝ ─► P'_o = R̂_o P_o + p̂_o [O·384]    (the clip's canonical clouds, constant; `haic_core::rot6`)
//! p̃ ++ (first k entries of each ŝ_o) ++ (P' if the variant reads points) ─► privilege adapter ─► ẑ [L]
//! actor input = p̃ ++ ẑ [P + L]
//! ```
//!
//! `k` (0, 9 or 21) and whether the points go in are the training run's world-model variant
//! ([`StudentSpec`]); the actor itself is the artifact's `actor`. [`StudentChain`] runs it for one
//! sample without allocating.

use haic_core::contract::{OBJECT_STATE_DIM, PROJECTED_DIM};
use haic_core::rot6::{project_object, RotationForm};
use haic_nn::{FrozenMlp, Mlp};
use serde::{Deserialize, Serialize};

/// The contract's description of a student's world model (`student` in the artifact's JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudentSpec {
    /// The training run's world-model variant (`proprio` … `haic`), for the reader.
    pub variant: String,
    /// Objects `O` the object adapter predicts.
    pub num_objects: usize,
    /// Leading entries of each object's predicted state the privilege adapter reads: 0, 9 or 21.
    pub state_entries: usize,
    /// Whether the privilege adapter reads the projected clouds.
    pub points: bool,
    /// How `R̂` is made from the predicted 6D rotation.
    pub rotation: RotationForm,
    /// Width `L` of the latent `ẑ`.
    pub latent_dim: usize,
    /// Sizes of the object adapter `[P, …, 21·O]`.
    pub object_sizes: Vec<usize>,
    /// Sizes of the privilege adapter `[P + O·(k + 384·points), …, L]`.
    pub privilege_sizes: Vec<usize>,
}

impl StudentSpec {
    /// The privilege adapter's input width for a `policy` of `p` features.
    pub fn privilege_in(&self, p: usize) -> usize {
        p + self.num_objects * (self.state_entries + if self.points { PROJECTED_DIM } else { 0 })
    }

    /// Checks the spec against a `policy` width `p` and an actor input width; the error names the
    /// field, what was expected and what was found.
    pub fn check(&self, p: usize, actor_in: usize) -> Result<(), (String, String, String)> {
        let bad = |f: &str, e: String, x: String| Err((format!("student.{f}"), e, x));
        if self.num_objects == 0 {
            return bad("num_objects", "≥ 1".into(), "0".into());
        }
        if ![0, 9, OBJECT_STATE_DIM].contains(&self.state_entries) {
            return bad(
                "state_entries",
                "0, 9 or 21".into(),
                self.state_entries.to_string(),
            );
        }
        let (o, l) = (
            self.object_sizes.as_slice(),
            self.privilege_sizes.as_slice(),
        );
        if o.len() < 2 || o[0] != p || o[o.len() - 1] != OBJECT_STATE_DIM * self.num_objects {
            return bad(
                "object_sizes",
                format!("[{p}, …, {}]", OBJECT_STATE_DIM * self.num_objects),
                format!("{o:?}"),
            );
        }
        if l.len() < 2 || l[0] != self.privilege_in(p) || l[l.len() - 1] != self.latent_dim {
            return bad(
                "privilege_sizes",
                format!("[{}, …, {}]", self.privilege_in(p), self.latent_dim),
                format!("{l:?}"),
            );
        }
        if actor_in != p + self.latent_dim {
            return bad(
                "latent_dim",
                format!("actor input {actor_in} − policy {p}"),
                self.latent_dim.to_string(),
            );
        }
        Ok(())
    }
}

/// A student's world-model networks and clouds, as the artifact carries them.
#[derive(Debug, Clone, PartialEq)]
pub struct StudentNet {
    /// What they are.
    pub spec: StudentSpec,
    /// The object adapter (the EMA copy that acted in training).
    pub object: Mlp,
    /// The privilege adapter (the EMA copy).
    pub privilege: Mlp,
    /// Canonical clouds `[O, 128, 3]`, m, each object's body frame.
    pub points: Vec<f32>,
}

/// [`StudentNet`] ready for single-sample inference with its buffers.
pub struct StudentChain {
    spec: StudentSpec,
    object: FrozenMlp,
    privilege: FrozenMlp,
    points: Vec<f32>,
    proj: Vec<f32>,
    priv_in: Vec<f32>,
    state: Vec<f32>,
}

impl StudentChain {
    /// Frozen copies of `net`'s networks and buffers sized for them.
    pub fn new(net: &StudentNet) -> Self {
        let o = net.spec.num_objects;
        StudentChain {
            spec: net.spec.clone(),
            object: FrozenMlp::new(&net.object),
            privilege: FrozenMlp::new(&net.privilege),
            points: net.points.clone(),
            proj: vec![0.0; o * PROJECTED_DIM],
            priv_in: vec![0.0; net.privilege.in_dim()],
            state: vec![0.0; o * OBJECT_STATE_DIM],
        }
    }

    /// Writes the actor input `p̃ ++ ẑ` into `out` `[P + L]` for the normalized `policy` `p̃`
    /// `[P]`. Allocates nothing.
    ///
    /// # Panics
    /// On wrong lengths.
    pub fn actor_input(&mut self, policy: &[f32], out: &mut [f32]) {
        let p = policy.len();
        let (o, k) = (self.spec.num_objects, self.spec.state_entries);
        self.state.copy_from_slice(self.object.forward_one(policy));
        self.priv_in[..p].copy_from_slice(policy);
        for j in 0..o {
            let s = &self.state[j * OBJECT_STATE_DIM..(j + 1) * OBJECT_STATE_DIM];
            self.priv_in[p + j * k..p + (j + 1) * k].copy_from_slice(&s[..k]);
        }
        if self.spec.points {
            for j in 0..o {
                let r = j * PROJECTED_DIM..(j + 1) * PROJECTED_DIM;
                let s = &self.state[j * OBJECT_STATE_DIM..(j + 1) * OBJECT_STATE_DIM];
                project_object(
                    s,
                    &self.points[r.clone()],
                    self.spec.rotation,
                    &mut self.proj[r],
                );
            }
            let q = p + o * k;
            self.priv_in[q..].copy_from_slice(&self.proj);
        }
        out[..p].copy_from_slice(policy);
        out[p..].copy_from_slice(self.privilege.forward_one(&self.priv_in));
    }

    /// The object adapter's `ŝ` of the last [`StudentChain::actor_input`] `[21·O]`.
    pub fn state_estimate(&self) -> &[f32] {
        &self.state
    }
}
