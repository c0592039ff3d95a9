//! A run's best periodic evaluation ([`BestEval`]), confirmed on more episodes before it is kept
//! (`BestEval::pooled`, [`BestEval::CONFIRM_FACTOR`]), and its copy in `RUN/best/` (`keep_best`).
//!
//! Why a confirmation: the periodic evaluation runs the same few seeded episodes (4 by default)
//! every 10 iterations, and the best of hundreds of such small samples is mostly a lucky one —
//! measured on box_1, default and board6 (docs/experiments/table_protocol_teachers.md,
//! hand_shape.md): a `best/` picked that way gave, over 64 episodes, no more and often less than the
//! run's later checkpoints. A periodic result that beats the kept one is therefore evaluated on
//! [`BestEval::CONFIRM_FACTOR`] times as many further episodes (other seeds), and the pool of both decides
//! and is what `record.json` keeps.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::checkpoint::{list_checkpoints, write_atomic};
use crate::LearnError;

/// The best periodic evaluation of a teacher run (or of a stage-2 student) so far, kept in
/// `RUN/best/`: its checkpoint (`ckpt_<iteration>.{bin,json}`, a copy of the one in
/// `checkpoints/`) and `record.json`. Ordered by success rate, then mean episode length, then
/// lower E_mpbpe.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestEval {
    /// Iteration of the evaluation.
    pub iteration: u64,
    /// Env steps then.
    pub env_steps: u64,
    /// 1 when the frame-0 episode reached the clip's end.
    pub eval_success: f64,
    /// Its length, control steps.
    pub eval_episode_length: f64,
    /// Its E_mpbpe, mm.
    pub eval_mpbpe_mm: f64,
    /// Frame-0 episodes behind these figures (per clip): the periodic evaluation's and its
    /// confirmation's. 0 in a record from before confirmations (its figures are the periodic
    /// evaluation's alone).
    #[serde(default)]
    pub episodes: usize,
}

impl BestEval {
    /// A confirmation runs this many times the periodic evaluation's episodes.
    pub const CONFIRM_FACTOR: usize = 3;

    /// Added to the run's seed for the confirmation's episodes (`haic eval --seed` of the same
    /// sum reproduces them), so they are not the periodic ones.
    pub const CONFIRM_SEED_OFFSET: u64 = 1_000_003;

    /// These figures pooled with a confirmation's `[success rate, mean length, mean E_mpbpe]`
    /// over `more` further episodes: each figure the episode-weighted mean of both.
    pub(crate) fn pooled(&self, more_figures: [f64; 3], more: usize) -> BestEval {
        let (a, b) = (self.episodes.max(1) as f64, more as f64);
        let mix = |x: f64, y: f64| (a * x + b * y) / (a + b);
        BestEval {
            eval_success: mix(self.eval_success, more_figures[0]),
            eval_episode_length: mix(self.eval_episode_length, more_figures[1]),
            eval_mpbpe_mm: mix(self.eval_mpbpe_mm, more_figures[2]),
            episodes: self.episodes.max(1) + more,
            ..*self
        }
    }

    /// Whether `confirmed` (a periodic result that beat the kept one, pooled with its
    /// confirmation) replaces the kept record `kept`: it must beat it, except that a record from
    /// before confirmations (`episodes` 0) is replaced as it was then, by the periodic result
    /// `periodic` beating it.
    pub(crate) fn replaces(confirmed: &BestEval, periodic: &BestEval, kept: &BestEval) -> bool {
        if kept.episodes == 0 {
            periodic.beats(kept)
        } else {
            confirmed.beats(kept)
        }
    }

    pub(crate) fn beats(&self, other: &BestEval) -> bool {
        let key = |b: &BestEval| (b.eval_success, b.eval_episode_length, -b.eval_mpbpe_mm);
        key(self).partial_cmp(&key(other)) == Some(std::cmp::Ordering::Greater)
    }

    /// The record in `best_dir` (`None` when there is none).
    ///
    /// # Errors
    /// An unreadable or malformed `record.json`.
    pub fn load(best_dir: &Path) -> Result<Option<Self>, LearnError> {
        let p = best_dir.join("record.json");
        if !p.is_file() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&p).map_err(LearnError::io(&p))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| LearnError::Config(format!("{}: {e}", p.display())))
    }
}

/// Replaces the checkpoint in `best_dir` by a copy of `ckpt` (`.bin` and `.json`) and writes
/// `record.json`; every file through a temporary and a rename.
pub(crate) fn keep_best(ckpt: &Path, best_dir: &Path, rec: &BestEval) -> Result<(), LearnError> {
    std::fs::create_dir_all(best_dir).map_err(LearnError::io(best_dir))?;
    let old = list_checkpoints(best_dir)?;
    for ext in ["bin", "json"] {
        let src = ckpt.with_extension(ext);
        let bytes = std::fs::read(&src).map_err(LearnError::io(&src))?;
        write_atomic(
            &best_dir.join(src.file_name().expect("a checkpoint file name")),
            &bytes,
        )?;
    }
    let json = serde_json::to_string_pretty(rec).map_err(|e| LearnError::Config(e.to_string()))?;
    write_atomic(&best_dir.join("record.json"), json.as_bytes())?;
    for (_, p) in old {
        if p.file_name() != ckpt.file_name() {
            let _ = std::fs::remove_file(&p);
            let _ = std::fs::remove_file(p.with_extension("json"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(s: f64, l: f64, e: f64) -> BestEval {
        BestEval {
            iteration: 0,
            env_steps: 0,
            eval_success: s,
            eval_episode_length: l,
            eval_mpbpe_mm: e,
            episodes: 4,
        }
    }

    #[test]
    fn the_best_evaluation_is_success_then_length_then_body_error() {
        assert!(b(1.0, 299.0, 120.0).beats(&b(0.0, 300.0, 30.0)));
        assert!(b(0.0, 250.0, 90.0).beats(&b(0.0, 246.0, 30.0)));
        assert!(b(0.0, 246.0, 30.0).beats(&b(0.0, 246.0, 36.0)));
        assert!(!b(0.0, 246.0, 36.0).beats(&b(0.0, 246.0, 36.0)));
        assert!(!b(0.0, f64::NAN, 1.0).beats(&b(0.0, 1.0, 1.0)));
    }

    /// 4 periodic episodes (success 0.5, 300 steps, 80 mm) pooled with 12 confirming ones
    /// (success 0.25, 200 steps, 100 mm): (4·0.5 + 12·0.25)/16 = 0.3125, (4·300 + 12·200)/16 =
    /// 225, (4·80 + 12·100)/16 = 95, over 16 episodes.
    #[test]
    fn a_confirmation_pools_by_episodes() {
        let p = b(0.5, 300.0, 80.0).pooled([0.25, 200.0, 100.0], 12);
        assert_eq!(
            (
                p.eval_success,
                p.eval_episode_length,
                p.eval_mpbpe_mm,
                p.episodes
            ),
            (0.3125, 225.0, 95.0, 16)
        );
        // A lucky periodic result that its confirmation does not bear out keeps the old record;
        let kept = BestEval {
            episodes: 16,
            ..b(0.0, 240.0, 90.0)
        };
        let lucky = b(0.0, 300.0, 90.0);
        let confirmed = lucky.pooled([0.0, 200.0, 90.0], 12);
        assert!(lucky.beats(&kept) && !BestEval::replaces(&confirmed, &lucky, &kept));
        // one it does replaces it.
        let confirmed = lucky.pooled([0.0, 250.0, 90.0], 12);
        assert!(BestEval::replaces(&confirmed, &lucky, &kept));
        // A record from before confirmations is replaced by a periodic result that beats it.
        let legacy = BestEval {
            episodes: 0,
            ..b(0.0, 280.0, 90.0)
        };
        let confirmed = lucky.pooled([0.0, 200.0, 90.0], 12);
        assert!(BestEval::replaces(&confirmed, &lucky, &legacy));
        let old: BestEval = serde_json::from_str(
            r#"{"iteration": 3, "env_steps": 6, "eval_success": 0.0, "eval_episode_length": 9.0, "eval_mpbpe_mm": 1.0}"#,
        )
        .unwrap();
        assert_eq!(old.episodes, 0);
    }
}
