//! The paper's ablation variants of the student's world model: which of the object adapter's
//! outputs the privilege adapter reads.
//!
//! | variant | object state into the privilege adapter | projected points | paper |
//! |---|---|---|---|
//! | `proprio` | none (the adapter reads `policy` only) | no | "joints + reference only" |
//! | `vec_pose` | `p̂`, `R̂` (9 per object) | no | "(p̂, R̂) fed as a vector" |
//! | `vec_dyn` | `p̂`, `R̂`, `v̂`, `ω̂`, `â`, `α̂` (21 per object) | no | "adds v̂ and â, as vectors" |
//! | `geo_pose` | `p̂`, `R̂` | `R̂P + p̂` | "(p̂, R̂) plus the projected points" |
//! | `haic` (default) | all 21 | `R̂P + p̂` | the full model, Eq. 1–3 |
//! | `rma` (baseline) | none; instead the last `H` steps of proprioception ([`super::history`]) | no | "RMA: an implicit latent" |
//!
//! **Decisions** (the authors released no code for the ablations; see
//! `../shared/notes/haic-world-model-from-code.md` §D): every variant keeps the same object
//! adapter, trained on the same Eq. 3 object loss (so its errors are comparable across the
//! table), and the same privilege adapter widths; only the privilege adapter's input changes.
//! `proprio` therefore still trains an object adapter it does not use. The baselines are not
//! world-model variants: `hdmi_star` (the paper's HDMI*, a deployable actor trained by PPO from
//! scratch without any object estimate) is `haic train --stage teacher --actor-obs policy`.
//! `rma` is the RMA baseline as a variant of the same two stages (the notes' "reasonable
//! build": the teacher's encoder latent regressed from a proprioceptive history, no object
//! supervision): its privilege adapter (RMA's adaptation module, an MLP here where RMA uses a
//! 1-D convolution) reads `policy ++ history` and no object estimate, so it differs from
//! `proprio` by the history alone; RMA's module reads the history only — ours also reads the
//! current `policy` row (the reference command is in it). Like `proprio` it still trains the
//! object adapter, unused, so the table's world-model error columns are filled the same way.
//! An `rma` student is not exportable: the deploy runtime keeps no proprioceptive history.

use serde::{Deserialize, Serialize};

use super::object_adapter::ROT6;

/// A world-model variant (module table).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// No object estimate reaches the latent.
    Proprio,
    /// Pose as a vector.
    VecPose,
    /// Pose, velocities and accelerations as vectors.
    VecDyn,
    /// Pose and the projected points.
    GeoPose,
    /// Everything: the paper's method.
    #[default]
    Haic,
    /// The RMA baseline: a proprioceptive history, no object estimate.
    Rma,
}

impl Variant {
    /// The paper's ablation variants, in its table order.
    pub const ALL: [Variant; 5] = [
        Variant::Proprio,
        Variant::VecPose,
        Variant::VecDyn,
        Variant::GeoPose,
        Variant::Haic,
    ];
    /// Every variant: the ablation, then the `rma` baseline.
    pub const WITH_BASELINES: [Variant; 6] = [
        Variant::Proprio,
        Variant::VecPose,
        Variant::VecDyn,
        Variant::GeoPose,
        Variant::Haic,
        Variant::Rma,
    ];

    /// The config / CLI name.
    pub fn as_str(self) -> &'static str {
        match self {
            Variant::Proprio => "proprio",
            Variant::VecPose => "vec_pose",
            Variant::VecDyn => "vec_dyn",
            Variant::GeoPose => "geo_pose",
            Variant::Haic => "haic",
            Variant::Rma => "rma",
        }
    }

    /// Parses [`Variant::as_str`].
    pub fn parse(s: &str) -> Option<Self> {
        Self::WITH_BASELINES.into_iter().find(|v| v.as_str() == s)
    }

    /// Leading entries of each object's 21-number state the privilege adapter reads: 0, 9
    /// (position and 6D rotation) or 21.
    pub fn state_entries(self) -> usize {
        match self {
            Variant::Proprio | Variant::Rma => 0,
            Variant::VecPose | Variant::GeoPose => ROT6.end,
            Variant::VecDyn | Variant::Haic => haic_core::contract::OBJECT_STATE_DIM,
        }
    }

    /// Leading entries of each object's 21-number state the object adapter is trained on
    /// ([`super::loss::block_mse`]): 9 (position and 6D rotation) for Vec-Pose and Geo-Pose, which
    /// "only predict the object's position and rotation" (paper §Ablation); 21 for the others
    /// (HAIC and Vec-Dyn read all of it; Proprio and RMA read none and their estimate is only
    /// reported).
    pub fn object_loss_entries(self) -> usize {
        match self {
            Variant::VecPose | Variant::GeoPose => ROT6.end,
            _ => haic_core::contract::OBJECT_STATE_DIM,
        }
    }

    /// Whether the privilege adapter reads the projected points.
    pub fn points(self) -> bool {
        matches!(self, Variant::GeoPose | Variant::Haic)
    }

    /// Whether the privilege adapter reads a proprioceptive history ([`super::history`]).
    pub fn history(self) -> bool {
        self == Variant::Rma
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_inputs_follow_the_table() {
        for v in Variant::WITH_BASELINES {
            assert_eq!(Variant::parse(v.as_str()), Some(v));
        }
        assert_eq!(
            Variant::parse("hdmi_star"),
            None,
            "a teacher baseline, not a world-model variant"
        );
        assert!(Variant::Rma.history() && Variant::ALL.iter().all(|v| !v.history()));
        assert_eq!(
            (Variant::Rma.state_entries(), Variant::Rma.points()),
            (0, false)
        );
        let t: Vec<(usize, bool)> = Variant::ALL
            .iter()
            .map(|v| (v.state_entries(), v.points()))
            .collect();
        assert_eq!(
            t,
            vec![(0, false), (9, false), (21, false), (9, true), (21, true)]
        );
        assert_eq!(Variant::default(), Variant::Haic);
    }
}
