//! A run's `log.csv`: the row of one iteration ([`IterLog`]), the column schema of a teacher's
//! and a stage-1/2 run's log ([`csv_header`], [`csv_header_stage1`]), the columns that time the
//! machine rather than the run ([`TIMING_COLUMNS`]), and the appending writer that keeps a
//! resumed run's rows up to its checkpoint (`CsvLog`).

use std::io::Write;
use std::path::Path;

use haic_env::reward::{NUM_TERMS, TERMS};
use serde::Serialize;

use crate::checkpoint::write_atomic;
use crate::plot;
use crate::runners::stage1::Stage1Log;
use crate::LearnError;

/// One iteration's log row (also a `log.csv` row).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterLog {
    /// Iterations completed (1-based, counting resumed ones).
    pub iteration: u64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// Environment steps of this iteration per second of its wall time.
    pub steps_per_s: f64,
    /// Seconds in `VecEnv::step` (physics, rewards, observations).
    pub sim_s: f64,
    /// Seconds in normalization and policy/value inference during the rollout.
    pub infer_s: f64,
    /// Seconds in GAE and the PPO update.
    pub learn_s: f64,
    /// Wall seconds since the start of training (all runs).
    pub wall_s: f64,
    /// Mean reward per env step over the rollout (without the time-out bootstrap).
    pub mean_reward: f64,
    /// Mean length (control steps) of the episodes finished this iteration (NaN if none).
    pub mean_episode_length: f64,
    /// Mean return of the episodes finished this iteration (NaN if none).
    pub mean_episode_return: f64,
    /// Episodes finished this iteration.
    pub episodes: usize,
    /// Fraction of them that reached the clip's end without termination (skateboard: and
    /// glided > 1 s); NaN if none finished.
    pub success_rate: f64,
    /// Mean value loss.
    pub value_loss: f64,
    /// Mean surrogate loss.
    pub surrogate_loss: f64,
    /// Mean policy entropy, nats.
    pub entropy: f64,
    /// Mean KL(old‖new) per mini-batch.
    pub kl: f64,
    /// Learning rate after the update.
    pub lr: f64,
    /// Mean action σ.
    pub action_std: f64,
    /// Mean fraction of clipped ratios.
    pub clip_fraction: f64,
    /// Mean gradient norm before clipping.
    pub grad_norm: f64,
    /// The periodic evaluation from frame 0 (see [`TrainConfig::eval_every`]): its success rate
    /// 0–1 (one episode: 1 = success, 0 = not), NaN when not run this iteration.
    pub eval_success: f64,
    /// Its mean episode length, control steps (NaN when not run).
    pub eval_episode_length: f64,
    /// Its mean E_mpbpe, mm (NaN when not run).
    pub eval_mpbpe_mm: f64,
    /// The student's periodic evaluation in stage 1 and 2 (in stage 2 the same as `eval_*`, the
    /// student being the acting policy): `[success rate, mean length in control steps, mean
    /// E_mpbpe in mm]`, NaN when not run; columns [`STUDENT_EVAL_COLUMNS`].
    pub eval_student: [f64; 3],
    /// Normalized entropy of the start-frame distribution (1 = uniform).
    pub start_entropy: f64,
    /// Most likely start bin (1 s each) and its probability.
    pub start_top1_bin: f64,
    /// See [`IterLog::start_top1_bin`].
    pub start_top1_p: f64,
    /// Share of this iteration's finished episodes ended by each termination rule, in
    /// [`haic_env::Termination::ALL`] order (NaN if none finished); `term/sim_unstable` counts
    /// episodes MuJoCo flagged as diverged.
    pub terminations: [f64; haic_env::Termination::ALL.len()],
    /// Per-episode mean of each weighted reward term, [`TERMS`] order (NaN if none finished).
    pub terms: [f64; NUM_TERMS],
    /// Stage 1's losses and world-model errors (`None` for a teacher-only run); columns
    /// [`crate::runners::stage1::CSV_COLUMNS`] after the reward terms.
    pub stage1: Option<Stage1Log>,
}

/// Column names of a stage-1 run's `log.csv`: [`csv_header`] then
/// [`crate::runners::stage1::CSV_COLUMNS`].
pub fn csv_header_stage1() -> Vec<String> {
    let mut h = csv_header();
    h.extend(
        crate::runners::stage1::CSV_COLUMNS
            .iter()
            .map(|s| s.to_string()),
    );
    h.extend(STUDENT_EVAL_COLUMNS.iter().map(|s| s.to_string()));
    h
}

/// The student's periodic evaluation in a stage-1/2 `log.csv`, after the stage-1 columns
/// ([`IterLog::eval_student`]).
pub const STUDENT_EVAL_COLUMNS: [&str; 3] = [
    "eval_student/success",
    "eval_student/episode_length",
    "eval_student/mpbpe_mm",
];

/// The `log.csv` columns that measure the machine rather than the run (seconds and rates): a
/// resumed run's log equals the uninterrupted run's in every other column.
pub const TIMING_COLUMNS: [&str; 6] = [
    "steps_per_s",
    "sim_s",
    "infer_s",
    "learn_s",
    "wall_s",
    "stage1/seconds",
];

/// Column names of a teacher run's `log.csv`.
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "iteration",
        "env_steps",
        "steps_per_s",
        "sim_s",
        "infer_s",
        "learn_s",
        "wall_s",
        "mean_reward",
        "mean_episode_length",
        "mean_episode_return",
        "episodes",
        "success_rate",
        "value_loss",
        "surrogate_loss",
        "entropy",
        "kl",
        "lr",
        "action_std",
        "clip_fraction",
        "grad_norm",
        "eval_success",
        "eval_episode_length",
        "eval_mpbpe_mm",
        "start_entropy",
        "start_top1_bin",
        "start_top1_p",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(
        haic_env::Termination::ALL
            .iter()
            .map(|t| format!("term/{}", t.as_str())),
    );
    h.extend(TERMS.iter().map(|t| format!("rew/{t}")));
    h
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

impl IterLog {
    /// The CSV row (NaN → empty field), in [`csv_header`] order.
    pub fn csv_row(&self) -> String {
        let mut f = vec![
            self.iteration.to_string(),
            self.env_steps.to_string(),
            num(self.steps_per_s),
            num(self.sim_s),
            num(self.infer_s),
            num(self.learn_s),
            num(self.wall_s),
            num(self.mean_reward),
            num(self.mean_episode_length),
            num(self.mean_episode_return),
            self.episodes.to_string(),
            num(self.success_rate),
            num(self.value_loss),
            num(self.surrogate_loss),
            num(self.entropy),
            num(self.kl),
            num(self.lr),
            num(self.action_std),
            num(self.clip_fraction),
            num(self.grad_norm),
            num(self.eval_success),
            num(self.eval_episode_length),
            num(self.eval_mpbpe_mm),
            num(self.start_entropy),
            num(self.start_top1_bin),
            num(self.start_top1_p),
        ];
        f.extend(self.terminations.iter().map(|&t| num(t)));
        f.extend(self.terms.iter().map(|&t| num(t)));
        if let Some(s1) = &self.stage1 {
            f.extend(s1.csv_fields().iter().map(|&v| num(v)));
            f.extend(self.eval_student.iter().map(|&v| num(v)));
        }
        f.join(",")
    }

    /// One human-readable line.
    pub fn summary_line(&self) -> String {
        format!(
            "it {:>6}  steps {:>10}  {:>8.0} st/s (sim {:.2}s infer {:.2}s learn {:.2}s)  rew {:.4}  ep_len {:.1}  ep_ret {:.2}  succ {:.2}  vloss {:.4}  surr {:.4}  kl {:.4}  lr {:.2e}  std {:.3}",
            self.iteration,
            self.env_steps,
            self.steps_per_s,
            self.sim_s,
            self.infer_s,
            self.learn_s,
            self.mean_reward,
            self.mean_episode_length,
            self.mean_episode_return,
            self.success_rate,
            self.value_loss,
            self.surrogate_loss,
            self.kl,
            self.lr,
            self.action_std
        )
    }
}

/// `log.csv`, appended row by row (flushed each row).
pub(crate) struct CsvLog {
    file: std::fs::File,
}

impl CsvLog {
    /// Opens `path`; when resuming at `keep_upto`, keeps the header and the rows of iterations
    /// ≤ `keep_upto` (rows a killed run logged after its last checkpoint are dropped) and
    /// returns them parsed for the curves.
    pub(crate) fn open(
        path: &Path,
        columns: Vec<String>,
        keep_upto: Option<u64>,
    ) -> Result<(Self, plot::History), LearnError> {
        let header = columns.join(",");
        let mut hist = plot::History::new(columns);
        let mut text = format!("{header}\n");
        if let (Some(upto), Ok(old)) = (keep_upto, std::fs::read_to_string(path)) {
            let mut lines = old.lines();
            let old_header = lines.next().unwrap_or("");
            // A log written by a version with fewer columns (a new `term/…` rule, say) keeps its
            // rows, each field moved under its column's name and the new columns left empty.
            let old_cols: Vec<&str> = old_header.split(',').collect();
            let remap: Option<Vec<Option<usize>>> = (old_header != header.as_str()
                && old_cols.iter().all(|c| hist.columns.iter().any(|n| n == c)))
            .then(|| {
                hist.columns
                    .iter()
                    .map(|n| old_cols.iter().position(|c| c == n))
                    .collect()
            });
            if old_header == header.as_str() || remap.is_some() {
                for l in lines {
                    let it = l.split(',').next().and_then(|s| s.parse::<u64>().ok());
                    if it.is_some_and(|i| i <= upto) {
                        let row = match &remap {
                            None => l.to_string(),
                            Some(m) => {
                                let f: Vec<&str> = l.split(',').collect();
                                m.iter()
                                    .map(|k| k.and_then(|k| f.get(k).copied()).unwrap_or(""))
                                    .collect::<Vec<_>>()
                                    .join(",")
                            }
                        };
                        text.push_str(&row);
                        text.push('\n');
                        hist.push_csv_row(&row);
                    }
                }
            } else if !old.is_empty() {
                let stamp = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_secs())
                    .unwrap_or(0);
                let aside = path.with_file_name(format!("log.{stamp}.csv"));
                std::fs::rename(path, &aside).map_err(LearnError::io(path))?;
            }
        }
        write_atomic(path, text.as_bytes())?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(LearnError::io(path))?;
        Ok((CsvLog { file }, hist))
    }

    pub(crate) fn push(&mut self, row: &str) -> Result<(), LearnError> {
        writeln!(self.file, "{row}")
            .and_then(|_| self.file.flush())
            .map_err(|e| LearnError::Io {
                path: "log.csv".into(),
                source: e,
            })
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("haic_learn_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// Resuming a run whose `log.csv` an older version wrote with fewer columns keeps its rows
    /// (up to the checkpoint), each field under its column's name and the new column empty; a log
    /// with a column the new header lacks is moved aside whole instead.
    #[test]
    fn a_resumed_log_keeps_the_rows_of_an_older_header() {
        let d = tmp("csv_remap");
        std::fs::create_dir_all(&d).unwrap();
        let path = d.join("log.csv");
        std::fs::write(&path, "iteration,a,c\n1,10,30\n2,11,31\n3,12,32\n").unwrap();
        let cols = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let (log, hist) =
            CsvLog::open(&path, cols(&["iteration", "a", "b", "c"]), Some(2)).unwrap();
        drop(log);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "iteration,a,b,c\n1,10,,30\n2,11,,31\n"
        );
        assert_eq!(hist.values[3], vec![30.0, 31.0]);
        assert!(hist.values[2].iter().all(|v| v.is_nan()));
        // A column that the new header lacks: nothing is dropped, the old file goes aside.
        std::fs::write(&path, "iteration,a,z\n1,10,5\n").unwrap();
        let (log, _) = CsvLog::open(&path, cols(&["iteration", "a"]), Some(2)).unwrap();
        drop(log);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "iteration,a\n");
        let aside: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with("log.1"))
            .collect();
        assert_eq!(aside.len(), 1);
        assert_eq!(
            std::fs::read_to_string(aside[0].path()).unwrap(),
            "iteration,a,z\n1,10,5\n"
        );
        std::fs::remove_dir_all(&d).ok();
    }
}
