//! `haic report`: the paper's simulation table, an ablation table and learning curves for a set
//! of training runs.
//!
//! A run folder is what `haic train` writes: `config.toml` (the resolved configuration),
//! `log.csv` (one row per iteration) and `checkpoints/ckpt_<iteration>.bin`. For each run the
//! latest checkpoint is evaluated with [`haic_learn::evaluate`] (episodes from clip frame 0, mean
//! actions) unless `RUN/eval/<ckpt-stem>_<physics>_<episodes>.json` already holds that
//! evaluation (same [`haic_learn::EVAL_SCHEMA`], checkpoint, iteration, physics and episodes; with
//! `--task T` the name is `<ckpt-stem>_<T>_<physics>_<episodes>.json`, with an evaluation seed
//! other than 0 it ends in `_seed<S>`); a fresh evaluation is written there atomically. Runs
//! that cannot be evaluated (no checkpoint yet, an evaluation that fails, e.g. a stage-1/2 run whose
//! checkpoint holds no student) are
//! listed with the reason.
//!
//! Written into the output folder ([`ReportOptions::out`]):
//!
//! * `results.md`, `results.csv` — one row per (task, method, run): success rate and the
//!   paper's metrics as mean ± population std over episodes in the paper's units (mm, 1e-3 rad;
//!   the CSV has all eleven), with the protocol (physics, episodes, seeds, checkpoint iteration,
//!   training budget in env steps and wall minutes from the last row of `log.csv`);
//! * `ablation.md`, `ablation.csv` — only when runs of one task have different variants (the
//!   config's `variant`, else the folder name): per task, one row per variant;
//! * `contact_thresholds.md`, `contact_thresholds.csv` — the paper's Table "Ablation study on
//!   contact reward thresholds" (`tab:ablation_thresholds`), only when two or more runs of one
//!   method on one task differ in the contact reward's `tolerance` (ε_tol) / `force_threshold`
//!   (F_thr) (Eq. 7–8), read from `config.toml`'s `[task_config.rewards.contact]`. "One task":
//!   resolved task configurations that are equal but for those two values and the bookkeeping
//!   fields `extends` and `description`, so `configs/default_contact_*.toml` (the paper's three
//!   rows on `default`, each its own task name) and `default` itself are one task. Per such
//!   group, one row per run, ordered like the paper (ε_tol descending, then F_thr ascending);
//!   when there is none, [`Report::notes`] says why in one line and an earlier report's files of
//!   that name in the output folder are removed;
//! * `curves_<column>.png` — [`CURVE_COLUMNS`] of every run's `log.csv` against env steps, one
//!   curve per run (columns no run has are left out).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use haic_core::metrics::METRICS;
use haic_learn::checkpoint::{latest_checkpoint, write_atomic};
use haic_learn::eval::{EvalOptions, EvalReport, Physics};
use haic_learn::eval_json::{check_schema, parse_eval_json};
use haic_learn::plot::{Canvas, History};
use haic_learn::world_model::{MeanStd, ObjectErrors};

use crate::plot::{panel, Series};
use crate::EvalError;

/// The `log.csv` columns drawn as `curves_<column>.png`, with their titles.
pub const CURVE_COLUMNS: [(&str, &str); 5] = [
    ("mean_reward", "mean reward per step (dt-scaled)"),
    (
        "mean_episode_length",
        "mean training episode length (steps)",
    ),
    (
        "eval_episode_length",
        "periodic frame-0 evaluation: mean episode length (steps)",
    ),
    (
        "eval_mpbpe_mm",
        "periodic frame-0 evaluation: mean E_mpbpe (mm)",
    ),
    ("success_rate", "training success rate"),
];

/// The metrics of `results.md` (the paper's simulation table), in its column order.
pub const TABLE_METRICS: [&str; 5] = ["E_mpbpe", "E_mpboe", "E_mpjpe", "E_mpope", "E_mpooe"];

/// The metrics of `contact_thresholds.md`: the paper's threshold table's columns (those of
/// [`TABLE_METRICS`] with E_g-mpbpe, which that table adds), in its order.
pub const THRESHOLD_METRICS: [&str; 6] = [
    "E_mpbpe",
    "E_g-mpbpe",
    "E_mpboe",
    "E_mpjpe",
    "E_mpope",
    "E_mpooe",
];

/// The contact reward's thresholds of a run (paper Eq. 7–8), from its `config.toml`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactThresholds {
    /// ε_tol, m (`task_config.rewards.contact.tolerance`).
    pub tolerance: f64,
    /// F_thr, N (`task_config.rewards.contact.force_threshold`).
    pub force_threshold: f64,
}

/// Settings of [`report`].
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// Run folders (`config.toml`, `log.csv`, `checkpoints/`).
    pub runs: Vec<PathBuf>,
    /// Output folder (created).
    pub out: PathBuf,
    /// Episodes per run.
    pub episodes: usize,
    /// Nominal or randomized physics.
    pub physics: Physics,
    /// Task to evaluate every run on (name or `.toml`); `None` = each run's own.
    pub task: Option<String>,
    /// Clip data root.
    pub data_root: PathBuf,
    /// Seed of the evaluation environments (matters under randomized physics only).
    pub seed: u64,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Episodes run side by side.
    pub parallel: usize,
}

impl ReportOptions {
    /// Defaults: 64 episodes, randomized physics (the table protocol), each run's task, seed 0, all cores, 16 side by side.
    pub fn new(runs: Vec<PathBuf>, out: impl Into<PathBuf>) -> Self {
        ReportOptions {
            runs,
            out: out.into(),
            episodes: 64,
            physics: Physics::Randomized,
            task: None,
            data_root: haic_env::spec::default_data_root(),
            seed: 0,
            threads: 0,
            parallel: 16,
        }
    }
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

fn run_error(path: impl Into<PathBuf>, message: impl Into<String>) -> EvalError {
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
fn contact_thresholds_of(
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
fn read_log(path: &Path) -> Result<History, EvalError> {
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

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(n).collect::<String>())
    }
}

/// Where a run's evaluation came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// Read from the run's `eval/` cache file.
    Cached,
    /// Evaluated now (and written to the cache).
    Evaluated,
    /// Not evaluated, with the reason.
    Skipped(String),
}

/// One run of a report.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The run.
    pub run: Run,
    /// Its evaluation (`None` when skipped).
    pub eval: Option<EvalReport>,
    /// Cached, evaluated or skipped.
    pub source: Source,
    /// The cache file (read or written).
    pub cache: Option<PathBuf>,
    /// Why an existing cache file was not used, if it was not.
    pub note: Option<String>,
}

/// What [`report`] did.
#[derive(Clone, Debug)]
pub struct Report {
    /// Per run, in the order given.
    pub runs: Vec<RunResult>,
    /// The files written into the output folder.
    pub files: Vec<PathBuf>,
    /// One line per optional table that was not written, saying why (`contact_thresholds.md`).
    pub notes: Vec<String>,
}

/// The cache file of a run's evaluation under `o` for checkpoint `ckpt`.
pub fn cache_path(run_dir: &Path, ckpt: &Path, o: &ReportOptions) -> PathBuf {
    let stem = ckpt
        .file_stem()
        .map_or_else(|| "ckpt".into(), |s| s.to_string_lossy().into_owned());
    let task = o.task.as_deref().map_or(String::new(), |t| {
        let t = Path::new(t)
            .file_stem()
            .map_or_else(|| t.to_string(), |s| s.to_string_lossy().into_owned());
        format!(
            "_{}",
            t.replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "_")
        )
    });
    let seed = if o.seed == 0 {
        String::new()
    } else {
        format!("_seed{}", o.seed)
    };
    run_dir.join("eval").join(format!(
        "{stem}{task}_{}_{}{seed}.json",
        o.physics.as_str(),
        o.episodes
    ))
}

/// Reads a cache file if it holds the evaluation asked for; `Err(reason)` when it does not.
fn read_cache(
    path: &Path,
    iteration: u64,
    ckpt: &Path,
    o: &ReportOptions,
) -> Result<EvalReport, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("unreadable: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("not JSON: {e}"))?;
    check_schema(&v)?;
    let r = parse_eval_json(&text)?;
    let same_file = r.checkpoint.file_name() == ckpt.file_name();
    if !same_file || r.iteration != iteration {
        return Err(format!(
            "it holds {} (iteration {}), not {}",
            r.checkpoint.display(),
            r.iteration,
            ckpt.display()
        ));
    }
    if r.physics != o.physics || r.episodes != o.episodes {
        return Err(format!(
            "it holds {} episodes under {} physics",
            r.episodes,
            r.physics.as_str()
        ));
    }
    if r.start_frame != 0 {
        return Err(format!(
            "its episodes start at frame {}, not 0",
            r.start_frame
        ));
    }
    Ok(r)
}

fn evaluate_run(run: Run, o: &ReportOptions) -> Result<RunResult, EvalError> {
    let skipped = |run: Run, why: String| RunResult {
        run,
        eval: None,
        source: Source::Skipped(why),
        cache: None,
        note: None,
    };
    let Some((iteration, ckpt)) = run.checkpoint.clone() else {
        let why = format!(
            "no checkpoint yet in {}",
            run.dir.join("checkpoints").display()
        );
        return Ok(skipped(run, why));
    };
    let cache = cache_path(&run.dir, &ckpt, o);
    let mut note = None;
    if cache.is_file() {
        match read_cache(&cache, iteration, &ckpt, o) {
            Ok(r) => {
                return Ok(RunResult {
                    run,
                    eval: Some(r),
                    source: Source::Cached,
                    cache: Some(cache),
                    note: None,
                })
            }
            Err(why) => {
                note = Some(format!(
                    "{} not used ({why}); evaluated again",
                    cache.display()
                ))
            }
        }
    }
    let eo = EvalOptions {
        task: o.task.clone(),
        data_root: o.data_root.clone(),
        episodes: o.episodes,
        seed: o.seed,
        threads: o.threads,
        parallel: o.parallel.max(1).min(o.episodes),
        physics: o.physics,
        // A stage-1/2 run is judged by its student (through the EMA world model).
        actor: if run.stage == Stage::Teacher {
            haic_learn::EvalActor::Teacher
        } else {
            haic_learn::EvalActor::Student
        },
        start_frame: 0,
    };
    let r = match haic_learn::evaluate(&ckpt, &eo) {
        Ok(r) => r,
        Err(e) => {
            return Ok(RunResult {
                note,
                ..skipped(run, format!("evaluation failed: {e}"))
            })
        }
    };
    let dir = run.dir.join("eval");
    std::fs::create_dir_all(&dir).map_err(|e| EvalError::io(&dir, e))?;
    let text = serde_json::to_string_pretty(&r.to_json()).expect("a JSON value serializes");
    write_atomic(&cache, format!("{text}\n").as_bytes())?;
    Ok(RunResult {
        run,
        eval: Some(r),
        source: Source::Evaluated,
        cache: Some(cache),
        note,
    })
}

/// Evaluates (or reads the cached evaluation of) every run and writes the tables and curves.
///
/// # Errors
/// No run or no episode; a folder that is not a run ([`Run::open`]); I/O failures. A run that
/// cannot be evaluated is not an error: it is listed with the reason ([`Source::Skipped`]).
pub fn report(o: &ReportOptions) -> Result<Report, EvalError> {
    if o.runs.is_empty() || o.episodes == 0 {
        return Err(EvalError::invalid(
            "report",
            "give at least one run folder and one episode",
        ));
    }
    // Read every run first: a bad folder stops the report before any evaluation.
    let runs = o
        .runs
        .iter()
        .map(|d| Run::open(d))
        .collect::<Result<Vec<_>, _>>()?;
    let results = runs
        .into_iter()
        .map(|r| evaluate_run(r, o))
        .collect::<Result<Vec<_>, _>>()?;
    std::fs::create_dir_all(&o.out).map_err(|e| EvalError::io(&o.out, e))?;
    let mut files = Vec::new();
    let mut write = |name: &str, bytes: &[u8]| -> Result<(), EvalError> {
        let p = o.out.join(name);
        write_atomic(&p, bytes)?;
        files.push(p);
        Ok(())
    };
    let rows = table_rows(&results);
    write(
        "results.md",
        results_markdown(&rows, &results, o).as_bytes(),
    )?;
    write("results.csv", results_csv(&rows, &results, o).as_bytes())?;
    if let Some((md, csv)) = ablation(&rows, o) {
        write("ablation.md", md.as_bytes())?;
        write("ablation.csv", csv.as_bytes())?;
    }
    let mut notes = Vec::new();
    match contact_thresholds(&rows, o) {
        Ok((md, csv)) => {
            write("contact_thresholds.md", md.as_bytes())?;
            write("contact_thresholds.csv", csv.as_bytes())?;
        }
        Err(why) => {
            let mut removed = Vec::new();
            for name in ["contact_thresholds.md", "contact_thresholds.csv"] {
                let p = o.out.join(name);
                if p.is_file() {
                    std::fs::remove_file(&p).map_err(|e| EvalError::io(&p, e))?;
                    removed.push(name);
                }
            }
            let removed = if removed.is_empty() {
                String::new()
            } else {
                format!(" (an earlier report's {} removed)", removed.join(", "))
            };
            notes.push(format!("contact_thresholds.md not written: {why}{removed}"));
        }
    }
    for (column, title) in CURVE_COLUMNS {
        if let Some(png) = curves(&results, column, title) {
            write(&format!("curves_{column}.png"), &png)?;
        }
    }
    Ok(Report {
        runs: results,
        files,
        notes,
    })
}

/// The evaluated runs, grouped by task in order of first appearance, then in the order given.
fn table_rows(results: &[RunResult]) -> Vec<(&RunResult, &EvalReport)> {
    let mut tasks: Vec<&str> = Vec::new();
    for r in results {
        if let Some(e) = &r.eval {
            if !tasks.contains(&e.task.as_str()) {
                tasks.push(&e.task);
            }
        }
    }
    let mut rows = Vec::new();
    for t in tasks {
        rows.extend(
            results
                .iter()
                .filter_map(|r| r.eval.as_ref().filter(|e| e.task == t).map(|e| (r, e))),
        );
    }
    rows
}

use haic_learn::eval::sig;

fn pm(e: &EvalReport, name: &str) -> String {
    e.metrics.get(name).map_or("--".into(), |s| {
        if s.mean.is_finite() {
            format!(
                "{} ± {}",
                sig(s.mean, 4),
                haic_learn::eval::sig_std(s.mean, s.std)
            )
        } else {
            "--".into()
        }
    })
}

fn unit(name: &str) -> &'static str {
    haic_core::metrics::metric_def(name).map_or("", |d| d.unit)
}

fn protocol(o: &ReportOptions) -> String {
    let physics = format!("{} physics ({})", o.physics.as_str(), o.physics.detail());
    format!(
        "Protocol: {physics}; {} episode{} per run from clip frame 0 with the deterministic policy (the Gaussian's mean); \
         evaluation seed {}; task: {}; the latest checkpoint of each run (its iteration in the table). Training budget: env \
         steps and wall minutes at the last row of the run's `log.csv`; train seed from its `config.toml`. Values: mean ± \
         population std over episodes; SR = success rate (the clip's end reached without termination).\n",
        o.episodes,
        if o.episodes == 1 { "" } else { "s" },
        o.seed,
        o.task.as_deref().map_or("each run's own".to_string(), |t| format!("`{t}`")),
    )
}

fn opt_u64(v: Option<u64>) -> String {
    v.map_or("--".into(), |v| v.to_string())
}

fn millions(v: f64) -> String {
    if v.is_finite() {
        format!("{:.2} M", v / 1e6)
    } else {
        "--".into()
    }
}

fn skipped_markdown(results: &[RunResult]) -> String {
    let mut s = String::new();
    let skipped: Vec<(&RunResult, &str)> = results
        .iter()
        .filter_map(|r| {
            if let Source::Skipped(w) = &r.source {
                Some((r, w.as_str()))
            } else {
                None
            }
        })
        .collect();
    if !skipped.is_empty() {
        s.push_str("\nNot evaluated:\n\n| run | task | stage | reason |\n|---|---|---|---|\n");
        for (r, why) in skipped {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                r.run.name,
                r.run.task,
                r.run.stage.as_str(),
                why.replace('|', "\\|")
            );
        }
    }
    s
}

fn results_markdown(
    rows: &[(&RunResult, &EvalReport)],
    results: &[RunResult],
    o: &ReportOptions,
) -> String {
    let mut s = String::from("# Simulation results\n\n");
    s.push_str(&protocol(o));
    s.push('\n');
    let mut h = vec![
        "task".to_string(),
        "method".into(),
        "run".into(),
        "iteration".into(),
        "env steps".into(),
        "wall (min)".into(),
        "train seed".into(),
        "SR".into(),
    ];
    h.extend(TABLE_METRICS.iter().map(|m| format!("{m} ({})", unit(m))));
    let _ = writeln!(s, "| {} |\n|{}", h.join(" | "), "---|".repeat(h.len()));
    for (r, e) in rows {
        let mut c = vec![
            e.task.clone(),
            r.run.method(),
            r.run.name.clone(),
            e.iteration.to_string(),
            millions(r.run.env_steps()),
            sig(r.run.wall_minutes(), 3),
            opt_u64(r.run.seed),
            format!("{:.0}%", 100.0 * e.success_rate),
        ];
        c.extend(TABLE_METRICS.iter().map(|m| pm(e, m)));
        let _ = writeln!(s, "| {} |", c.join(" | "));
    }
    if rows.is_empty() {
        s.push_str("\n(no run could be evaluated)\n");
    }
    s.push_str(&skipped_markdown(results));
    s
}

/// A CSV field, quoted when it needs to be.
/// Writes one CSV row of a table: the cells in `head`, then the run's evaluated iteration,
/// env steps, wall minutes, seed, success rate and mean episode length, then `mean, std` of each
/// of `metrics` (empty cells where absent), then the cells in `tail`.
fn write_csv_row(
    csv: &mut String,
    mut row: Vec<String>,
    r: &RunResult,
    e: &EvalReport,
    metrics: &[&str],
    tail: Vec<String>,
) {
    row.extend([
        e.iteration.to_string(),
        num(r.run.env_steps()),
        num(r.run.wall_minutes()),
        opt_u64(r.run.seed).replace("--", ""),
        num(e.success_rate),
        num(e.mean_episode_length),
    ]);
    for m in metrics {
        let st = e.metrics.get(m);
        row.push(st.map_or(String::new(), |x| num(x.mean)));
        row.push(st.map_or(String::new(), |x| num(x.std)));
    }
    row.extend(tail);
    let _ = writeln!(
        csv,
        "{}",
        row.iter()
            .map(|x| csv_field(x))
            .collect::<Vec<_>>()
            .join(",")
    );
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// A unit as a column-name suffix: `mm`, `mrad`, `mm_per_frame`, `mm_per_frame2`, `mrad_per_frame`.
fn unit_slug(u: &str) -> String {
    u.replace("1e-3 rad", "mrad")
        .replace("/frame^2", "_per_frame2")
        .replace("/frame", "_per_frame")
}

fn results_csv(
    rows: &[(&RunResult, &EvalReport)],
    results: &[RunResult],
    o: &ReportOptions,
) -> String {
    let mut h: Vec<String> = [
        "task",
        "method",
        "run",
        "stage",
        "variant",
        "status",
        "checkpoint",
        "iteration",
        "env_steps",
        "wall_minutes",
        "train_seed",
        "num_envs",
        "physics",
        "episodes",
        "eval_seed",
        "success_rate",
        "glide_rate",
        "mean_episode_length",
        "mean_return",
    ]
    .map(String::from)
    .to_vec();
    for m in &METRICS {
        let (n, u) = (m.name.replace('-', "_"), unit_slug(m.unit));
        h.push(format!("{n}_{u}"));
        h.push(format!("{n}_std_{u}"));
    }
    h.push("note".into());
    let mut s = format!("{}\n", h.join(","));
    let common = |r: &RunResult, status: &str| -> Vec<String> {
        vec![
            r.run.task.clone(),
            r.run.method(),
            r.run.name.clone(),
            r.run.stage.as_str().into(),
            r.run.variant.clone().unwrap_or_default(),
            status.into(),
        ]
    };
    for (r, e) in rows {
        let status = if r.source == Source::Cached {
            "cached"
        } else {
            "evaluated"
        };
        let mut c = common(r, status);
        c[0] = e.task.clone();
        c.extend([
            e.checkpoint.display().to_string(),
            e.iteration.to_string(),
            num(r.run.env_steps()),
            num(r.run.wall_minutes()),
            opt_u64(r.run.seed).replace("--", ""),
            opt_u64(r.run.num_envs).replace("--", ""),
            e.physics.as_str().into(),
            e.episodes.to_string(),
            o.seed.to_string(),
            num(e.success_rate),
            e.glide_rate.map_or(String::new(), num),
            num(e.mean_episode_length),
            num(e.mean_return),
        ]);
        for m in &METRICS {
            let st = e.metrics.get(m.name);
            c.push(st.map_or(String::new(), |x| num(x.mean)));
            c.push(st.map_or(String::new(), |x| num(x.std)));
        }
        c.push(r.note.clone().unwrap_or_default());
        let _ = writeln!(
            s,
            "{}",
            c.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(",")
        );
    }
    for r in results {
        if let Source::Skipped(why) = &r.source {
            let mut c = common(r, "skipped");
            c.push(
                r.run
                    .checkpoint
                    .as_ref()
                    .map_or(String::new(), |c| c.1.display().to_string()),
            );
            c.push(
                r.run
                    .checkpoint
                    .as_ref()
                    .map_or(String::new(), |c| c.0.to_string()),
            );
            c.extend([
                num(r.run.env_steps()),
                num(r.run.wall_minutes()),
                opt_u64(r.run.seed).replace("--", ""),
                opt_u64(r.run.num_envs).replace("--", ""),
            ]);
            c.extend([
                o.physics.as_str().to_string(),
                o.episodes.to_string(),
                o.seed.to_string(),
            ]);
            c.resize(h.len() - 1, String::new());
            c.push(why.clone());
            let _ = writeln!(
                s,
                "{}",
                c.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(",")
            );
        }
    }
    s
}

/// The object adapter's errors in the ablation table (a student's evaluation, mean ± std over
/// its steps × objects; `--` for a teacher): CSV slug with unit, Markdown header, field.
type WmColumn = (&'static str, &'static str, fn(&ObjectErrors) -> MeanStd);
const WM_COLUMNS: [WmColumn; 6] = [
    ("pos_m", "ŝ pos (m)", |w| w.pos_m),
    ("rot_rad", "ŝ rot (rad)", |w| w.rot_rad),
    ("lin_vel_mps", "ŝ lin vel (m/s)", |w| w.lin_vel_mps),
    ("ang_vel_radps", "ŝ ang vel (rad/s)", |w| w.ang_vel_radps),
    ("lin_acc_mps2", "ŝ lin acc (m/s²)", |w| w.lin_acc_mps2),
    ("ang_acc_radps2", "ŝ ang acc (rad/s²)", |w| {
        w.ang_acc_radps2
    }),
];

/// The CSV cells of [`WM_COLUMNS`] (`mean, std` each; empty for a teacher).
fn wm_csv(e: &EvalReport) -> Vec<String> {
    WM_COLUMNS
        .iter()
        .flat_map(|(_, _, get)| match &e.world_model {
            Some(w) => [num(get(w).mean), num(get(w).std)],
            None => [String::new(), String::new()],
        })
        .collect()
}

/// Per task with runs of at least two variants: one row per run, variant first.
fn ablation(rows: &[(&RunResult, &EvalReport)], o: &ReportOptions) -> Option<(String, String)> {
    let mut tasks: Vec<&str> = Vec::new();
    for (_, e) in rows {
        if !tasks.contains(&e.task.as_str()) {
            tasks.push(&e.task);
        }
    }
    tasks.retain(|t| {
        let mut v: Vec<String> = rows
            .iter()
            .filter(|(_, e)| e.task == *t)
            .map(|(r, _)| r.run.variant_label())
            .collect();
        v.sort();
        v.dedup();
        v.len() > 1
    });
    if tasks.is_empty() {
        return None;
    }
    let mut md = String::from("# Ablation\n\n");
    md.push_str(&protocol(o));
    md.push_str(
        "Variant: the run's `variant` in `config.toml`, else its folder name; residual and actor input from the run's \
         policy contract.\n",
    );
    let mut csv = String::from("task,variant,run,stage,residual,actor_input,iteration,env_steps,wall_minutes,train_seed,success_rate,mean_episode_length");
    for m in TABLE_METRICS {
        let u = unit_slug(unit(m));
        let _ = write!(csv, ",{m}_{u},{m}_std_{u}");
    }
    for (slug, _, _) in WM_COLUMNS {
        let _ = write!(csv, ",wm_{slug},wm_{slug}_std");
    }
    csv.push('\n');
    for t in tasks {
        let _ = writeln!(md, "\n## `{t}`\n");
        let mut h = vec![
            "variant".to_string(),
            "run".into(),
            "stage".into(),
            "residual".into(),
            "actor input".into(),
            "iteration".into(),
            "env steps".into(),
            "wall (min)".into(),
            "SR".into(),
            "length (steps)".into(),
        ];
        h.extend(TABLE_METRICS.iter().map(|m| format!("{m} ({})", unit(m))));
        h.extend(WM_COLUMNS.iter().map(|(_, head, _)| head.to_string()));
        let _ = writeln!(md, "| {} |\n|{}", h.join(" | "), "---|".repeat(h.len()));
        for (r, e) in rows.iter().filter(|(_, e)| e.task == t) {
            let yes_no = |b: Option<bool>| b.map_or("--", |b| if b { "on" } else { "off" });
            let mut c = vec![
                r.run.variant_label(),
                r.run.name.clone(),
                r.run.stage.as_str().into(),
                yes_no(r.run.residual).into(),
                r.run.actor_input.clone().unwrap_or_else(|| "--".into()),
                e.iteration.to_string(),
                millions(r.run.env_steps()),
                sig(r.run.wall_minutes(), 3),
                format!("{:.0}%", 100.0 * e.success_rate),
                sig(e.mean_episode_length, 4),
            ];
            c.extend(TABLE_METRICS.iter().map(|m| pm(e, m)));
            c.extend(WM_COLUMNS.iter().map(|(_, _, get)| {
                e.world_model.as_ref().map_or("--".into(), |w| {
                    let m = get(w);
                    format!(
                        "{} ± {}",
                        sig(m.mean, 3),
                        haic_learn::eval::sig_std(m.mean, m.std)
                    )
                })
            }));
            let _ = writeln!(md, "| {} |", c.join(" | "));
            let f = vec![
                t.to_string(),
                r.run.variant_label(),
                r.run.name.clone(),
                r.run.stage.as_str().into(),
                r.run.residual.map_or(String::new(), |b| b.to_string()),
                r.run.actor_input.clone().unwrap_or_default(),
            ];
            write_csv_row(&mut csv, f, r, e, &TABLE_METRICS, wm_csv(e));
        }
    }
    Some((md, csv))
}

/// A row of the threshold table: the run, its evaluation, its thresholds.
type ThresholdRow<'a> = (&'a RunResult, &'a EvalReport, ContactThresholds);

/// The groups of the threshold table: runs of one method and one task key (see [`Run::task_key`])
/// with at least two different thresholds, in order of first appearance; each group's rows
/// ordered like the paper (ε_tol descending, then F_thr ascending, then as given).
fn threshold_groups<'a>(
    rows: &[(&'a RunResult, &'a EvalReport)],
) -> Result<Vec<Vec<ThresholdRow<'a>>>, String> {
    type Row<'a> = ThresholdRow<'a>;
    let mut groups: Vec<(String, &toml::Table, Vec<Row<'a>>)> = Vec::new();
    for (r, e) in rows {
        let (Some(c), Some(key)) = (r.run.contact, r.run.task_key.as_ref()) else {
            continue;
        };
        let method = r.run.method();
        match groups
            .iter_mut()
            .find(|(m, k, _)| *m == method && *k == key)
        {
            Some(g) => g.2.push((r, e, c)),
            None => groups.push((method, key, vec![(r, e, c)])),
        }
    }
    if groups.is_empty() {
        return Err(if rows.is_empty() {
            "no run was evaluated".into()
        } else {
            "no evaluated run's config.toml records its task configuration (`[task_config.rewards.contact]`)".into()
        });
    }
    let mut out = Vec::new();
    for (_, _, mut g) in groups {
        let mut pairs: Vec<(f64, f64)> = g
            .iter()
            .map(|x| (x.2.tolerance, x.2.force_threshold))
            .collect();
        pairs.sort_by(|a, b| a.partial_cmp(b).expect("thresholds are finite"));
        pairs.dedup();
        if pairs.len() < 2 {
            continue;
        }
        g.sort_by(|a, b| {
            b.2.tolerance
                .total_cmp(&a.2.tolerance)
                .then(a.2.force_threshold.total_cmp(&b.2.force_threshold))
        });
        out.push(g);
    }
    if out.is_empty() {
        return Err("no two evaluated runs of one task and method differ in the contact reward's tolerance / force_threshold \
                    (`[task_config.rewards.contact]` in config.toml)"
            .into());
    }
    Ok(out)
}

/// `contact_thresholds.{md,csv}`: the paper's threshold table per group of [`threshold_groups`];
/// `Err(why)` when there is no group.
fn contact_thresholds(
    rows: &[(&RunResult, &EvalReport)],
    o: &ReportOptions,
) -> Result<(String, String), String> {
    let groups = threshold_groups(rows)?;
    let mut md = String::from("# Contact reward thresholds\n\n");
    md.push_str(&protocol(o));
    md.push_str(
        "ε_tol (m) and F_thr (N): the contact reward's `tolerance` and `force_threshold` (paper Eq. 7–8, Table \
         \"Ablation study on contact reward thresholds\") the run trained with, from `[task_config.rewards.contact]` in \
         its `config.toml`. One table per method and task: runs whose resolved task configurations are equal but for \
         these two values (and the task's name, `extends` and `description`). Rows ordered like the paper's table \
         (ε_tol descending, then F_thr ascending).\n",
    );
    let mut csv = String::from("group,task,method,tolerance_m,force_threshold_n,run,iteration,env_steps,wall_minutes,train_seed,success_rate,mean_episode_length");
    for m in THRESHOLD_METRICS {
        let (n, u) = (m.replace('-', "_"), unit_slug(unit(m)));
        let _ = write!(csv, ",{n}_{u},{n}_std_{u}");
    }
    csv.push('\n');
    for (k, g) in groups.iter().enumerate() {
        let mut tasks: Vec<&str> = Vec::new();
        for (r, _, _) in g {
            if !tasks.contains(&r.run.task.as_str()) {
                tasks.push(&r.run.task);
            }
        }
        let tasks = tasks
            .iter()
            .map(|t| format!("`{t}`"))
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(
            md,
            "\n## {}. {tasks}, method `{}`\n",
            k + 1,
            g[0].0.run.method()
        );
        let mut h = vec!["ε_tol (m)".to_string(), "F_thr (N)".into(), "SR".into()];
        h.extend(
            THRESHOLD_METRICS
                .iter()
                .map(|m| format!("{m} ({})", unit(m))),
        );
        h.extend(
            [
                "task",
                "run",
                "iteration",
                "env steps",
                "wall (min)",
                "train seed",
            ]
            .map(String::from),
        );
        let _ = writeln!(md, "| {} |\n|{}", h.join(" | "), "---|".repeat(h.len()));
        for (r, e, c) in g {
            let mut cells = vec![
                c.tolerance.to_string(),
                c.force_threshold.to_string(),
                format!("{:.0}%", 100.0 * e.success_rate),
            ];
            cells.extend(THRESHOLD_METRICS.iter().map(|m| pm(e, m)));
            cells.extend([
                r.run.task.clone(),
                r.run.name.clone(),
                e.iteration.to_string(),
                millions(r.run.env_steps()),
                sig(r.run.wall_minutes(), 3),
                opt_u64(r.run.seed),
            ]);
            let _ = writeln!(md, "| {} |", cells.join(" | "));
            let f = vec![
                (k + 1).to_string(),
                r.run.task.clone(),
                r.run.method(),
                num(c.tolerance),
                num(c.force_threshold),
                r.run.name.clone(),
            ];
            write_csv_row(&mut csv, f, r, e, &THRESHOLD_METRICS, Vec::new());
        }
    }
    Ok((md, csv))
}

/// One panel: `column` of every run's log against env steps (rows without a value left out, so
/// the every-K-iterations `eval_*` columns join up); `None` when no run has a value.
fn curves(results: &[RunResult], column: &str, title: &str) -> Option<Vec<u8>> {
    let series: Vec<Series> = results
        .iter()
        .filter_map(|r| {
            let (x, y) = (r.run.log.column("env_steps")?, r.run.log.column(column)?);
            let points: Vec<(f64, f64)> = x
                .iter()
                .zip(y)
                .map(|(&a, &b)| (a, b))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            (!points.is_empty()).then_some(Series {
                name: &r.run.name,
                points,
            })
        })
        .collect();
    if series.is_empty() {
        return None;
    }
    let (w, h) = (720usize, 420usize);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let range = (column == "success_rate").then_some((0.0, 1.0));
    panel(
        &mut c,
        (0, 0, w, h),
        &format!("{title} vs env steps"),
        &series,
        range,
    );
    Some(c.to_png())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_become_column_suffixes() {
        assert_eq!(unit_slug("mm"), "mm");
        assert_eq!(unit_slug("1e-3 rad"), "mrad");
        assert_eq!(unit_slug("mm/frame^2"), "mm_per_frame2");
        assert_eq!(unit_slug("1e-3 rad/frame"), "mrad_per_frame");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(sig(81.234, 4), "81.23");
        assert_eq!(sig(f64::NAN, 4), "--");
    }

    #[test]
    fn cache_names_carry_the_protocol() {
        let mut o = ReportOptions::new(vec![], "out");
        o.episodes = 3;
        let ck = Path::new("r/checkpoints/ckpt_000002.bin");
        assert_eq!(
            cache_path(Path::new("r"), ck, &o),
            Path::new("r/eval/ckpt_000002_randomized_3.json")
        );
        o.task = Some("configs/box_1 segment.toml".into());
        o.seed = 4;
        o.physics = Physics::Nominal;
        assert_eq!(
            cache_path(Path::new("r"), ck, &o),
            Path::new("r/eval/ckpt_000002_box_1_segment_nominal_3_seed4.json")
        );
    }
}
