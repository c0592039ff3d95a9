//! A training run folder, read strictly: `config.toml` (task, stage, variant, contract, contact
//! thresholds, the task key), `log.csv` and the latest checkpoint's name ([`Run::open`]).

use std::path::{Path, PathBuf};

use haic_learn::checkpoint::latest_checkpoint;
use haic_learn::plot::History;

use crate::EvalError;

/// The contact reward's thresholds of a run (paper Eq. 7–8), from its `config.toml`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactThresholds {
    /// ε_tol, m (`task_config.rewards.contact.tolerance`).
    pub tolerance: f64,
    /// F_thr, N (`task_config.rewards.contact.force_threshold`).
    pub force_threshold: f64,
}

/// The training stage of a run, from its `config.toml` (`stage1` / `stage2` tables).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// PPO on the privileged teacher.
    Teacher,
    /// Stage 1: world model and student next to the teacher.
    Distill,
    /// Stage 2: the student under PPO through the world model.
    Finetune,
}

impl Stage {
    /// `teacher` / `distill` / `finetune` (the names of `haic train --stage`).
    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Teacher => "teacher",
            Stage::Distill => "distill",
            Stage::Finetune => "finetune",
        }
    }
}

/// A training run folder, read.
#[derive(Clone, Debug)]
pub struct Run {
    /// The folder.
    pub dir: PathBuf,
    /// Its name (the last path component).
    pub name: String,
    /// The task it trained on (`config.toml`'s `task`).
    pub task: String,
    /// Its stage.
    pub stage: Stage,
    /// `config.toml`'s `variant`, when it has one.
    pub variant: Option<String>,
    /// Training seed.
    pub seed: Option<u64>,
    /// Parallel environments of training.
    pub num_envs: Option<u64>,
    /// The teacher adds the reference action (`contract.residual_actions`).
    pub residual: Option<bool>,
    /// The actor's input groups (`contract.actor_input`), joined by `+`.
    pub actor_input: Option<String>,
    /// The contact reward's thresholds it trained with; `None` when `config.toml` has no
    /// `task_config` (a hand-written or foreign config).
    pub contact: Option<ContactThresholds>,
    /// Its resolved task configuration without the contact thresholds, `extends` and
    /// `description`: runs with equal keys trained the same task but for those thresholds.
    pub task_key: Option<toml::Table>,
    /// `log.csv`.
    pub log: History,
    /// The latest checkpoint: iteration and file.
    pub checkpoint: Option<(u64, PathBuf)>,
}

pub(super) fn run_error(path: impl Into<PathBuf>, message: impl Into<String>) -> EvalError {
    EvalError::Run {
        path: path.into(),
        message: message.into(),
    }
}

impl Run {
    /// Reads a run folder: `config.toml`, `log.csv` and the latest checkpoint's name.
    ///
    /// # Errors
    /// [`EvalError::Run`] naming the file and what was expected: not a folder, no
    /// `config.toml` or `log.csv`, a `config.toml` that is not TOML or has no `task`, a
    /// `task_config` without a non-negative finite `rewards.contact.tolerance` and
    /// `force_threshold`, a `log.csv` without its header columns or with a malformed row.
    pub fn open(dir: &Path) -> Result<Run, EvalError> {
        const WHAT: &str = "a training run folder (config.toml, log.csv, checkpoints/ckpt_*.bin, as `haic train` writes)";
        if !dir.is_dir() {
            return Err(run_error(dir, format!("not a folder: expected {WHAT}")));
        }
        let cfg_path = dir.join("config.toml");
        if !cfg_path.is_file() {
            return Err(run_error(&cfg_path, format!("missing: expected {WHAT}")));
        }
        let text = std::fs::read_to_string(&cfg_path).map_err(|e| EvalError::io(&cfg_path, e))?;
        let cfg: toml::Table = text.parse().map_err(|e| {
            run_error(
                &cfg_path,
                format!("expected the TOML `haic train` writes: {e}"),
            )
        })?;
        let task = cfg
            .get("task")
            .and_then(|v| v.as_str())
            .ok_or_else(|| run_error(&cfg_path, "expected a string `task` (the run's task)"))?
            .to_string();
        let stage = if cfg.contains_key("stage2") {
            Stage::Finetune
        } else if cfg.contains_key("stage1") {
            Stage::Distill
        } else {
            Stage::Teacher
        };
        let int = |k: &str| {
            cfg.get(k)
                .and_then(|v| v.as_integer())
                .and_then(|v| u64::try_from(v).ok())
        };
        let contract = cfg.get("contract").and_then(|c| c.as_table());
        let (contact, task_key) = match cfg.get("task_config") {
            None => (None, None),
            Some(tc) => {
                let (c, key) = contact_thresholds_of(tc, &cfg_path)?;
                (Some(c), Some(key))
            }
        };
        let log_path = dir.join("log.csv");
        if !log_path.is_file() {
            return Err(run_error(&log_path, format!("missing: expected {WHAT}")));
        }
        let log = read_log(&log_path)?;
        let checkpoint = latest_checkpoint(&dir.join("checkpoints"))?;
        Ok(Run {
            dir: dir.to_path_buf(),
            name: dir
                .canonicalize()
                .ok()
                .as_deref()
                .unwrap_or(dir)
                .file_name()
                .map_or_else(
                    || dir.display().to_string(),
                    |s| s.to_string_lossy().into_owned(),
                ),
            task,
            stage,
            // The world-model variant of a student run (`[stage1.world_model] variant`, or
            // stage 2's), else a top-level `variant`.
            variant: ["stage2", "stage1"]
                .iter()
                .find_map(|st| cfg.get(*st)?.get("world_model")?.get("variant")?.as_str())
                .or_else(|| cfg.get("variant").and_then(|v| v.as_str()))
                .map(str::to_string),
            seed: int("seed"),
            num_envs: int("num_envs"),
            residual: contract
                .and_then(|c| c.get("residual_actions"))
                .and_then(|v| v.as_bool()),
            actor_input: contract
                .and_then(|c| c.get("actor_input"))
                .and_then(|v| v.as_array())
                .map(|a| {
                    a.iter()
                        .filter_map(|g| g.as_str())
                        .collect::<Vec<_>>()
                        .join("+")
                }),
            contact,
            task_key,
            log,
            checkpoint,
        })
    }

    /// The method of the tables: the config's `variant`, else the stage (`teacher`, …).
    pub fn method(&self) -> String {
        self.variant
            .clone()
            .unwrap_or_else(|| self.stage.as_str().to_string())
    }

    /// The variant of the ablation table: the config's `variant`, else the folder name.
    pub fn variant_label(&self) -> String {
        self.variant.clone().unwrap_or_else(|| self.name.clone())
    }

    fn last(&self, column: &str) -> f64 {
        self.log
            .column(column)
            .and_then(|c| c.last().copied())
            .unwrap_or(f64::NAN)
    }

    /// Env steps of training so far (`log.csv`'s last row; NaN without rows).
    pub fn env_steps(&self) -> f64 {
        self.last("env_steps")
    }

    /// Wall-clock minutes of training so far (`log.csv`'s last `wall_s`; NaN without rows).
    pub fn wall_minutes(&self) -> f64 {
        self.last("wall_s") / 60.0
    }
}

/// The contact thresholds of a `config.toml`'s `task_config`, and that table without them (nor
/// `extends` and `description`).
pub(super) fn contact_thresholds_of(
    tc: &toml::Value,
    cfg_path: &Path,
) -> Result<(ContactThresholds, toml::Table), EvalError> {
    const FIELD: &str = "task_config.rewards.contact";
    let Some(tc) = tc.as_table() else {
        return Err(run_error(cfg_path, format!("field `task_config`: expected a table (the run's resolved task configuration), found a {}", tc.type_str())));
    };
    let contact = tc.get("rewards").and_then(|r| r.get("contact"));
    let number = |name: &str, what: &str| -> Result<f64, EvalError> {
        let expected = format!("expected a finite number ≥ 0 ({what}, paper Eq. 7–8)");
        let v = contact.and_then(|c| c.get(name)).ok_or_else(|| {
            run_error(
                cfg_path,
                format!("field `{FIELD}.{name}`: missing; {expected}"),
            )
        })?;
        let x = match v {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            toml::Value::String(t) => {
                return Err(run_error(
                    cfg_path,
                    format!("field `{FIELD}.{name}`: {expected}, found the string {t:?}"),
                ))
            }
            other => {
                return Err(run_error(
                    cfg_path,
                    format!(
                        "field `{FIELD}.{name}`: {expected}, found a {}",
                        other.type_str()
                    ),
                ))
            }
        };
        if !(x.is_finite() && x >= 0.0) {
            return Err(run_error(
                cfg_path,
                format!("field `{FIELD}.{name}`: {expected}, found {x}"),
            ));
        }
        Ok(x)
    };
    let c = ContactThresholds {
        tolerance: number("tolerance", "ε_tol in m")?,
        force_threshold: number("force_threshold", "F_thr in N")?,
    };
    let mut key = tc.clone();
    key.remove("extends");
    key.remove("description");
    if let Some(ct) = key
        .get_mut("rewards")
        .and_then(|r| r.get_mut("contact"))
        .and_then(|c| c.as_table_mut())
    {
        ct.remove("tolerance");
        ct.remove("force_threshold");
    }
    Ok((c, key))
}

/// Reads `log.csv` strictly: a header with `iteration`, `env_steps` and `wall_s`, then rows of
/// as many fields, each a number or empty (NaN).
pub(super) fn read_log(path: &Path) -> Result<History, EvalError> {
    let text = std::fs::read_to_string(path).map_err(|e| EvalError::io(path, e))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    for need in ["iteration", "env_steps", "wall_s"] {
        if !columns.iter().any(|c| c == need) {
            return Err(run_error(
                path,
                format!("expected the training log's header (iteration,env_steps,…,wall_s,…) with a `{need}` column, found `{}`", truncate(header, 80)),
            ));
        }
    }
    let mut h = History::new(columns);
    for (k, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != h.columns.len() {
            return Err(run_error(
                path,
                format!(
                    "line {}: expected {} fields like the header, found {}",
                    k + 2,
                    h.columns.len(),
                    fields.len()
                ),
            ));
        }
        if let Some((i, f)) = fields
            .iter()
            .enumerate()
            .find(|(_, f)| !f.trim().is_empty() && f.trim().parse::<f64>().is_err())
        {
            return Err(run_error(
                path,
                format!(
                    "line {}, column `{}`: expected a number or nothing, found `{}`",
                    k + 2,
                    h.columns[i],
                    truncate(f, 40)
                ),
            ));
        }
        h.push_csv_row(line);
    }
    Ok(h)
}

pub(super) fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(n).collect::<String>())
    }
}
