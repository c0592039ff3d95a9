//! The proprioceptive history of the `rma` baseline: the last `H` control steps of what the
//! robot measures, as the input of RMA's adaptation module (Kumar et al. 2021, "RMA: Rapid
//! Motor Adaptation for Legged Robots": φ(x_{t−k:t}, a_{t−k:t}) → ẑ over the last 0.5 s).
//!
//! * **Frame** (one control step, 87 numbers, sliced from the *normalized* `policy` row the
//!   world model reads): `base_ang_vel` 3, `projected_gravity` 3, the first block of
//!   `joint_pos_history` 29 (its first lag; 0 in every shipped task), `joint_vel` 29, the most
//!   recent `prev_actions` block 23. Canonical joint order, action order as the `policy` group.
//! * **History** `[H, 87]` per env, newest first: slot 0 is the current step. At an episode's
//!   first observation every slot takes that observation (no frames from the episode before).
//! * `H` = [`super::WorldModelConfig::history_steps`] (default 25 steps = 0.5 s at 50 Hz, RMA's
//!   window).
//!
//! [`ProprioHistory`] is the per-env ring the rollouts and the evaluation push into; it never
//! allocates after construction.

use haic_core::robot::{NUM_ACTIONS, NUM_JOINTS};
use haic_env::obs::ObsGroup;
use serde::{Deserialize, Serialize};

use crate::LearnError;

/// Numbers per history frame: 3 + 3 + 29 + 29 + 23.
pub const FRAME_DIM: usize = 3 + 3 + NUM_JOINTS + NUM_JOINTS + NUM_ACTIONS;

/// Which columns of a `policy` row make one frame, and how many frames are kept.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HistorySpec {
    /// Frames `H`.
    pub steps: usize,
    /// `(first column, length)` of each slice of the `policy` row, in frame order; lengths sum
    /// to [`FRAME_DIM`].
    pub segments: Vec<(usize, usize)>,
}

impl HistorySpec {
    /// The spec for a `policy` group layout and `steps` frames (see the module docs).
    ///
    /// # Errors
    /// [`LearnError::Config`] for `steps` 0, or a layout without one of the five proprioceptive
    /// terms (or with one shorter than a frame needs).
    pub fn from_layout(policy: &ObsGroup, steps: usize) -> Result<Self, LearnError> {
        if steps == 0 {
            return Err(LearnError::Config(
                "world_model.history_steps must be ≥ 1 for the rma variant".into(),
            ));
        }
        let want: [(&str, usize); 5] = [
            ("base_ang_vel", 3),
            ("projected_gravity", 3),
            ("joint_pos_history", NUM_JOINTS),
            ("joint_vel", NUM_JOINTS),
            ("prev_actions", NUM_ACTIONS),
        ];
        let mut segments = Vec::with_capacity(want.len());
        for (name, len) in want {
            let mut start = 0;
            let mut found = None;
            for t in &policy.terms {
                if t.name == name {
                    found = Some(t.size);
                    break;
                }
                start += t.size;
            }
            match found {
                Some(size) if size >= len => segments.push((start, len)),
                Some(size) => {
                    return Err(LearnError::Config(format!(
                        "rma history: the `policy` term `{name}` has {size} numbers, a frame takes its first {len}"
                    )))
                }
                None => return Err(LearnError::Config(format!("rma history: the `policy` group has no term `{name}`"))),
            }
        }
        Ok(HistorySpec { steps, segments })
    }

    /// Numbers per frame.
    pub fn frame_dim(&self) -> usize {
        self.segments.iter().map(|s| s.1).sum()
    }

    /// Numbers per env: `steps · frame_dim`.
    pub fn dim(&self) -> usize {
        self.steps * self.frame_dim()
    }

    /// The `policy` width the segments need at least.
    pub fn min_policy_dim(&self) -> usize {
        self.segments.iter().map(|&(s, l)| s + l).max().unwrap_or(0)
    }

    /// Flat form for a checkpoint: `[steps, start₀, len₀, start₁, len₁, …]`.
    pub fn to_u64(&self) -> Vec<u64> {
        let mut v = vec![self.steps as u64];
        for &(s, l) in &self.segments {
            v.push(s as u64);
            v.push(l as u64);
        }
        v
    }

    /// Inverse of [`HistorySpec::to_u64`].
    ///
    /// # Errors
    /// [`LearnError::Config`] on an even length, zero steps or an empty segment list.
    pub fn from_u64(v: &[u64]) -> Result<Self, LearnError> {
        if v.len() < 3 || v.len().is_multiple_of(2) || v[0] == 0 {
            return Err(LearnError::Config(format!(
                "rma history spec: {} numbers {v:?}, expected [steps ≥ 1, start, len, …]",
                v.len()
            )));
        }
        let segments = v[1..]
            .chunks(2)
            .map(|c| (c[0] as usize, c[1] as usize))
            .collect();
        Ok(HistorySpec {
            steps: v[0] as usize,
            segments,
        })
    }
}

/// Per-env history rings `[n, H, F]`, newest frame first (see the module docs); saved with a
/// checkpoint for an exact resume (`crate::resume_state`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProprioHistory {
    spec: HistorySpec,
    num_envs: usize,
    /// `[n, H, F]`.
    buf: Vec<f32>,
    /// Whether each env has received a frame yet.
    primed: Vec<bool>,
}

impl ProprioHistory {
    /// Empty histories for `num_envs` envs.
    pub fn new(spec: HistorySpec, num_envs: usize) -> Self {
        let d = spec.dim();
        ProprioHistory {
            spec,
            num_envs,
            buf: vec![0.0; num_envs * d],
            primed: vec![false; num_envs],
        }
    }

    /// The spec.
    pub fn spec(&self) -> &HistorySpec {
        &self.spec
    }

    /// Envs.
    pub fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Pushes the frame of each env's `policy` row (`policy` `[n, stride]`, the first columns
    /// the normalized `policy` group): where `first[e]` is non-zero, or the env has no frame
    /// yet, every slot takes the new frame; otherwise the older frames move back one slot and
    /// the oldest is dropped.
    ///
    /// # Panics
    /// On lengths that disagree with `n`, `stride` or the spec.
    pub fn push(&mut self, policy: &[f32], stride: usize, first: &[u8]) {
        let (n, f, h) = (self.num_envs, self.spec.frame_dim(), self.spec.steps);
        assert!(
            stride >= self.spec.min_policy_dim(),
            "history: rows of {stride} numbers, the frame needs {}",
            self.spec.min_policy_dim()
        );
        assert_eq!(policy.len(), n * stride, "history: policy rows");
        assert_eq!(first.len(), n, "history: first flags");
        for e in 0..n {
            let row = &policy[e * stride..(e + 1) * stride];
            let env = &mut self.buf[e * h * f..(e + 1) * h * f];
            if first[e] != 0 || !self.primed[e] {
                for slot in 0..h {
                    write_frame(&self.spec.segments, row, &mut env[slot * f..(slot + 1) * f]);
                }
                self.primed[e] = true;
            } else {
                env.copy_within(0..(h - 1) * f, f);
                write_frame(&self.spec.segments, row, &mut env[..f]);
            }
        }
    }

    /// The histories `[n, H·F]`, newest frame first.
    pub fn rows(&self) -> &[f32] {
        &self.buf
    }
}

/// Pushes `policy` `[n, stride]` into the history in `slot` (built for `spec` and `n =
/// first.len()` envs when there is none or it has another env count) and returns its rows
/// `[n, H·F]`; returns `&[]` and leaves `slot` alone when `spec` is `None` (a variant without a
/// history). The one entry point of the rollouts and the student's policy.
pub fn push_into<'a>(
    slot: &'a mut Option<ProprioHistory>,
    spec: Option<&HistorySpec>,
    policy: &[f32],
    stride: usize,
    first: &[u8],
) -> &'a [f32] {
    let Some(spec) = spec else { return &[] };
    if slot
        .as_ref()
        .is_none_or(|h| h.num_envs() != first.len() || h.spec() != spec)
    {
        *slot = Some(ProprioHistory::new(spec.clone(), first.len()));
    }
    let h = slot.as_mut().expect("just built");
    h.push(policy, stride, first);
    h.rows()
}

fn write_frame(segments: &[(usize, usize)], row: &[f32], out: &mut [f32]) {
    let mut k = 0;
    for &(s, l) in segments {
        out[k..k + l].copy_from_slice(&row[s..s + l]);
        k += l;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haic_core::contract::ObsTerm;

    fn group() -> ObsGroup {
        let t = |name: &str, size| ObsTerm {
            name: name.into(),
            size,
        };
        ObsGroup {
            name: "policy",
            terms: vec![
                t("base_ang_vel", 3),
                t("projected_gravity", 3),
                t("joint_pos_history", 2 * NUM_JOINTS),
                t("joint_vel", NUM_JOINTS),
                t("prev_actions", 3 * NUM_ACTIONS),
                t("ref_phase", 1),
            ],
        }
    }

    #[test]
    fn the_frame_takes_the_first_block_of_each_proprioceptive_term() {
        let s = HistorySpec::from_layout(&group(), 4).unwrap();
        // Offsets by hand: 0, 3, 6, 6 + 58 = 64, 64 + 29 = 93.
        assert_eq!(
            s.segments,
            vec![(0, 3), (3, 3), (6, 29), (64, 29), (93, 23)]
        );
        assert_eq!(s.frame_dim(), FRAME_DIM);
        assert_eq!(FRAME_DIM, 87);
        assert_eq!(s.dim(), 4 * 87);
        assert_eq!(HistorySpec::from_u64(&s.to_u64()).unwrap(), s);
        assert!(HistorySpec::from_layout(&group(), 0).is_err());
        let mut g = group();
        g.terms.retain(|t| t.name != "joint_vel");
        let e = HistorySpec::from_layout(&g, 4).unwrap_err().to_string();
        assert!(e.contains("joint_vel"), "{e}");
    }

    #[test]
    fn frames_shift_back_and_an_episode_start_fills_every_slot() {
        // A 3-column "policy" row, a frame of columns 0 and 2, three slots, two envs.
        let spec = HistorySpec {
            steps: 3,
            segments: vec![(0, 1), (2, 1)],
        };
        let mut h = ProprioHistory::new(spec, 2);
        let row = |a: f32, b: f32| [a, 9.0, a + 0.5, b, 9.0, b + 0.5];
        h.push(&row(1.0, 10.0), 3, &[0, 0]); // unprimed: fills
        assert_eq!(
            h.rows(),
            &[1.0, 1.5, 1.0, 1.5, 1.0, 1.5, 10.0, 10.5, 10.0, 10.5, 10.0, 10.5]
        );
        h.push(&row(2.0, 20.0), 3, &[0, 0]);
        h.push(&row(3.0, 30.0), 3, &[0, 1]); // env 1 starts an episode
        assert_eq!(
            h.rows(),
            &[3.0, 3.5, 2.0, 2.5, 1.0, 1.5, 30.0, 30.5, 30.0, 30.5, 30.0, 30.5]
        );
        h.push(&row(4.0, 40.0), 3, &[0, 0]); // the oldest frame of env 0 is dropped
        assert_eq!(
            h.rows(),
            &[4.0, 4.5, 3.0, 3.5, 2.0, 2.5, 40.0, 40.5, 30.0, 30.5, 30.0, 30.5]
        );
    }

    #[test]
    fn push_into_builds_the_ring_once_and_is_a_no_op_without_a_spec() {
        let spec = HistorySpec {
            steps: 2,
            segments: vec![(1, 1)],
        };
        let mut slot = None;
        assert!(push_into(&mut slot, None, &[1.0, 2.0], 2, &[0]).is_empty());
        assert!(slot.is_none());
        assert_eq!(
            push_into(&mut slot, Some(&spec), &[1.0, 2.0], 2, &[0]),
            &[2.0, 2.0]
        );
        assert_eq!(
            push_into(&mut slot, Some(&spec), &[1.0, 3.0], 2, &[0]),
            &[3.0, 2.0],
            "kept, not rebuilt"
        );
        // Another env count rebuilds it.
        assert_eq!(
            push_into(&mut slot, Some(&spec), &[0.0, 5.0, 0.0, 6.0], 2, &[0, 0]),
            &[5.0, 5.0, 6.0, 6.0]
        );
    }
}
