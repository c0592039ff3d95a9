//! A run's best periodic nominal evaluation ([`BestEval`]) and its copy in `RUN/best/`
//! (`keep_best`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::checkpoint::{list_checkpoints, write_atomic};
use crate::LearnError;

/// The best periodic nominal evaluation of a teacher run (or of a stage-2 student) so far, kept in `RUN/best/`: its
/// checkpoint (`ckpt_<iteration>.{bin,json}`, a copy of the one in `checkpoints/`) and
/// `record.json`. Ordered by success, then episode length, then lower E_mpbpe, so the first
/// frame-0 episode that reaches the clip's end is kept even when later iterations lose it.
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
}

impl BestEval {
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

    #[test]
    fn the_best_evaluation_is_success_then_length_then_body_error() {
        let b = |s: f64, l: f64, e: f64| BestEval {
            iteration: 0,
            env_steps: 0,
            eval_success: s,
            eval_episode_length: l,
            eval_mpbpe_mm: e,
        };
        assert!(b(1.0, 299.0, 120.0).beats(&b(0.0, 300.0, 30.0)));
        assert!(b(0.0, 250.0, 90.0).beats(&b(0.0, 246.0, 30.0)));
        assert!(b(0.0, 246.0, 30.0).beats(&b(0.0, 246.0, 36.0)));
        assert!(!b(0.0, 246.0, 36.0).beats(&b(0.0, 246.0, 36.0)));
        assert!(!b(0.0, f64::NAN, 1.0).beats(&b(0.0, 1.0, 1.0)));
    }
}
