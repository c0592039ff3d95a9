//! The sweep plan (`PLAN.toml`): what to train, and its expansion into runs with stable names.
//!
//! ```toml
//! tasks = ["default"]                 # shipped task names or task files (relative to the plan)
//! stages = ["teacher", "distill"]     # a chain; each stage starts from the one before
//! variants = ["haic", "proprio"]      # world-model variants (or the baselines `teacher`, `hdmi_star`)
//! seeds = [1, 2]
//!
//! [train]                             # `haic train` flags for every run
//! envs = 64
//! iterations = 500                    # per stage (the sweep adds the stage before's iterations)
//! mini_batches = 2
//!
//! [stage.distill]                     # on top of [train], for one stage
//! iterations = 300
//!
//! # or: every chain's stage 1 starts from one trained teacher (stages = ["distill", …])
//! # teacher = "../runs/default_grip_enc_s1/best"
//!
//! [slurm]
//! time_minutes = 240
//! cpus_per_task = 8
//! ```

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The three training stages, in chain order.
pub const STAGES: [&str; 3] = ["teacher", "distill", "finetune"];
/// The paper's world-model variants (the student's privilege adapter inputs; `--stage distill`).
pub const WM_VARIANTS: [&str; 6] = ["proprio", "vec_pose", "vec_dyn", "geo_pose", "haic", "rma"];
/// Baselines that are a teacher stage alone: the privileged teacher and HDMI*.
pub const TEACHER_VARIANTS: [&str; 2] = ["teacher", "hdmi_star"];

/// A sweep plan, as written in its TOML file. Unknown fields are errors.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Tasks: shipped task names (`default`, `box_1`, …, see `haic task list`) or task files
    /// ending in `.toml` (a relative path is relative to the plan's folder). Required, non-empty.
    pub tasks: Vec<String>,
    /// The stages of each run chain, in order: one of `["teacher"]`, `["distill"]`,
    /// `["teacher", "distill"]`, `["distill", "finetune"]`, `["teacher", "distill", "finetune"]`.
    /// `distill` after `teacher` starts from that teacher (`haic train --teacher`), `finetune`
    /// from the distill run (`--from`). Default `["teacher"]`.
    #[serde(default = "default_stages")]
    pub stages: Vec<String>,
    /// Variants, one run chain each: the world-model variants `proprio`, `vec_pose`, `vec_dyn`,
    /// `geo_pose`, `haic` (need a `distill` stage; passed to it as `--variant`), or the baselines
    /// `teacher` (the privileged teacher) and `hdmi_star` (HDMI*), which are `stages =
    /// ["teacher"]` alone. Default: `["haic"]` with a distill stage, else `["teacher"]`.
    #[serde(default)]
    pub variants: Option<Vec<String>>,
    /// Training seeds (`haic train --seed`), one run chain each. Default `[0]`.
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    /// One trained teacher every chain's stage 1 starts from (`haic train --teacher`): a run
    /// folder, a checkpoints folder (its latest checkpoint) or a `.bin` checkpoint; relative to
    /// the plan's folder. It must carry the privileged encoder (`--priv-encoder on`) and the
    /// plan's stages must start with `distill`. The variants then differ only in their world
    /// model and student, not in their teacher. Default: none (stage 1 trains its own teacher
    /// from scratch, or starts from the chain's teacher stage).
    #[serde(default)]
    pub teacher: Option<PathBuf>,
    /// Clip data root for every run (`haic train --data`; relative to the plan's folder).
    /// Default: `$HAIC_DATA` or `../shared/data`, as `haic train`.
    #[serde(default)]
    pub data: Option<PathBuf>,
    /// `haic train` settings for every run.
    #[serde(default)]
    pub train: TrainOverrides,
    /// Per-stage settings on top of `[train]`: `[stage.teacher]`, `[stage.distill]`,
    /// `[stage.finetune]`.
    #[serde(default)]
    pub stage: StageOverrides,
    /// Slurm job settings (`--backend slurm` only).
    #[serde(default)]
    pub slurm: SlurmOptions,
}

fn default_stages() -> Vec<String> {
    vec!["teacher".into()]
}
fn default_seeds() -> Vec<u64> {
    vec![0]
}

/// `[stage.<name>]` tables.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StageOverrides {
    /// Settings of the teacher stage.
    pub teacher: Option<TrainOverrides>,
    /// Settings of stage 1 (distill).
    pub distill: Option<TrainOverrides>,
    /// Settings of stage 2 (finetune).
    pub finetune: Option<TrainOverrides>,
}

/// `haic train` flags a plan may set; every field optional, absent = `haic train`'s default.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrainOverrides {
    /// Parallel environments (`--envs`, ≥ 1). Default 64.
    pub envs: Option<usize>,
    /// Iterations of this stage (≥ 1). The sweep passes `--iterations` = the iteration the stage
    /// before ended at + this, because a stage continues its predecessor's counter. One of
    /// `iterations` and `minutes` is required per stage.
    pub iterations: Option<u64>,
    /// Wall-clock budget of one attempt of this stage, minutes (`--minutes`, > 0). A requeued run
    /// gets the full budget again.
    pub minutes: Option<f64>,
    /// PPO mini-batches per epoch (`--mini-batches`, ≥ 1). Default 8.
    pub mini_batches: Option<usize>,
    /// Checkpoint every this many iterations (`--checkpoint-every`); a preempted run resumes
    /// from its last one. Default 25.
    pub checkpoint_every: Option<u64>,
    /// Checkpoints kept (`--keep-checkpoints`, ≥ 1). Default 5.
    pub keep_checkpoints: Option<usize>,
    /// Threads (`--threads`; 0 = all cores). Default: under Slurm `$SLURM_CPUS_PER_TASK`,
    /// otherwise 0.
    pub threads: Option<usize>,
    /// Frame-0 evaluation every this many iterations (`--eval-every`; 0 = never). Default 10.
    pub eval_every: Option<u64>,
    /// Initial action noise σ, action units (`--init-std`, > 0). Default 0.5.
    pub init_std: Option<f32>,
    /// `privileged` or `policy` (`--actor-obs`). Default `privileged`.
    pub actor_obs: Option<String>,
    /// `auto`, `on` or `off` (`--residual`). Default `auto`.
    pub residual: Option<String>,
    /// `adaptive` or `uniform` (`--start-sampling`). Default `adaptive`.
    pub start_sampling: Option<String>,
    /// `on` or `off` (`--priv-encoder`). Default: on for distill, off for the teacher.
    pub priv_encoder: Option<String>,
    /// `mse` or `kl` (`--distill-loss`; distill stage only). Default `mse`.
    pub distill_loss: Option<String>,
    /// `on` or `off` (`--gravity-ff`: the residual teacher's gravity compensation). Default `off`.
    pub gravity_ff: Option<String>,
    /// Grip feedforward, N per hand (`--grip-ff`, ≥ 0; 0 = off). Default off.
    pub grip_ff: Option<f64>,
    /// PPO's step mask (`--step-mask`): `"K"` leaves rows at episode step ≤ K out of the
    /// losses, `"off"` counts every row. Default `"1"`.
    pub step_mask: Option<String>,
}

impl TrainOverrides {
    /// `self` with every field `over` sets replaced.
    fn merged(&self, over: &TrainOverrides) -> TrainOverrides {
        macro_rules! pick {
            ($($f:ident),*) => { TrainOverrides { $($f: over.$f.clone().or_else(|| self.$f.clone())),* } };
        }
        pick!(
            envs,
            iterations,
            minutes,
            mini_batches,
            checkpoint_every,
            keep_checkpoints,
            threads,
            eval_every,
            init_std,
            actor_obs,
            residual,
            start_sampling,
            priv_encoder,
            distill_loss,
            gravity_ff,
            grip_ff,
            step_mask
        )
    }
}

/// `[slurm]`: what each array job asks for.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SlurmOptions {
    /// Partition (`--partition`). Default: the cluster's default partition.
    pub partition: Option<String>,
    /// Account (`--account`). Default none.
    pub account: Option<String>,
    /// QOS (`--qos`). Default none.
    pub qos: Option<String>,
    /// Time limit of one attempt, minutes (`--time`, ≥ 1). Default 60.
    #[serde(default = "default_time")]
    pub time_minutes: u64,
    /// CPUs per run (`--cpus-per-task`, ≥ 1); also the run's `--threads` unless set. Default 2.
    #[serde(default = "default_cpus")]
    pub cpus_per_task: u32,
    /// Memory per run, MiB (`--mem`). Default: the partition's default.
    pub mem_mb: Option<u64>,
    /// Seconds before the time limit at which Slurm sends the warning signal (`--signal=B:USR1@S`,
    /// 1–65535): the run checkpoints and requeues itself. Default 120.
    #[serde(default = "default_signal")]
    pub signal_seconds: u32,
    /// Runs of one stage allowed at once (`--array=…%N`). Default: no limit.
    pub max_running: Option<u32>,
    /// Extra `#SBATCH` options, each starting with `--` (e.g. `"--gres=gpu:1"`). Default none.
    #[serde(default)]
    pub extra: Vec<String>,
}

fn default_time() -> u64 {
    60
}
fn default_cpus() -> u32 {
    2
}
fn default_signal() -> u32 {
    120
}

impl Default for SlurmOptions {
    fn default() -> Self {
        SlurmOptions {
            partition: None,
            account: None,
            qos: None,
            time_minutes: default_time(),
            cpus_per_task: default_cpus(),
            mem_mb: None,
            signal_seconds: default_signal(),
            max_running: None,
            extra: Vec::new(),
        }
    }
}

/// One training run of the sweep.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunSpec {
    /// `<task>__<stage>__<variant>__s<seed>`: the run folder's name under `DIR/runs/`.
    pub name: String,
    /// The task as given to `haic train --task` (a task file made absolute).
    pub task: String,
    pub stage: String,
    pub variant: String,
    pub seed: u64,
    /// Index of the run's chain (task × variant × seed): its Slurm array task id in every stage.
    pub index: usize,
    /// The run this one starts from (the stage before in its chain).
    pub after: Option<String>,
    /// The plan's shared teacher (absolute path) for a chain's first (distill) stage.
    #[serde(default)]
    pub teacher: Option<String>,
    /// The shared teacher's iteration: a distill stage from it continues that counter.
    #[serde(default)]
    pub teacher_iteration: Option<u64>,
    /// This stage's iterations (added to where the run before ended) or minutes.
    pub iterations: Option<u64>,
    pub minutes: Option<f64>,
    /// Whether `threads` was set by the plan (else Slurm's CPU count or all cores).
    pub threads: Option<usize>,
    /// The `haic train` flags shared by a fresh start and a resume (no --out/--resume/--teacher/
    /// --from/--iterations/--threads).
    pub flags: Vec<String>,
    /// Flags of a fresh start only (`--task`; a resume reads the task from its checkpoint).
    pub fresh_flags: Vec<String>,
}

/// A plan read and checked, with the file it came from.
pub struct LoadedPlan {
    pub path: PathBuf,
    pub plan: Plan,
    pub runs: Vec<RunSpec>,
}

fn err_field(file: &Path, field: &str, got: &str, expected: &str) -> anyhow::Error {
    anyhow::anyhow!("{}: {field} = {got}: expected {expected}", file.display())
}

fn one_of(file: &Path, field: &str, v: &Option<String>, allowed: &[&str]) -> Result<()> {
    if let Some(v) = v {
        if !allowed.contains(&v.as_str()) {
            return Err(err_field(
                file,
                field,
                &format!("{v:?}"),
                &format!("one of {}", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

fn check_overrides(file: &Path, table: &str, o: &TrainOverrides) -> Result<()> {
    let f = |k: &str| format!("{table}.{k}");
    if o.envs == Some(0) {
        return Err(err_field(file, &f("envs"), "0", "at least 1"));
    }
    if o.iterations == Some(0) {
        return Err(err_field(file, &f("iterations"), "0", "at least 1"));
    }
    if let Some(m) = o.minutes {
        if !(m.is_finite() && m > 0.0) {
            return Err(err_field(
                file,
                &f("minutes"),
                &m.to_string(),
                "a positive number of minutes",
            ));
        }
    }
    if o.mini_batches == Some(0) {
        return Err(err_field(file, &f("mini_batches"), "0", "at least 1"));
    }
    if o.keep_checkpoints == Some(0) {
        return Err(err_field(file, &f("keep_checkpoints"), "0", "at least 1"));
    }
    if let Some(s) = o.init_std {
        if !(s.is_finite() && s > 0.0) {
            return Err(err_field(
                file,
                &f("init_std"),
                &s.to_string(),
                "a positive σ in action units",
            ));
        }
    }
    one_of(
        file,
        &f("actor_obs"),
        &o.actor_obs,
        &["privileged", "policy"],
    )?;
    one_of(file, &f("residual"), &o.residual, &["auto", "on", "off"])?;
    one_of(
        file,
        &f("start_sampling"),
        &o.start_sampling,
        &["adaptive", "uniform"],
    )?;
    one_of(file, &f("priv_encoder"), &o.priv_encoder, &["on", "off"])?;
    one_of(file, &f("distill_loss"), &o.distill_loss, &["mse", "kl"])?;
    one_of(file, &f("gravity_ff"), &o.gravity_ff, &["on", "off"])?;
    if let Some(n) = o.grip_ff {
        if !(n.is_finite() && n >= 0.0) {
            return Err(err_field(
                file,
                &f("grip_ff"),
                &n.to_string(),
                "a force in N ≥ 0 (0 = off)",
            ));
        }
    }
    if let Some(m) = &o.step_mask {
        if m != "off" && m.parse::<u32>().is_err() {
            return Err(err_field(
                file,
                &f("step_mask"),
                &format!("{m:?}"),
                "\"off\" or a step count ≥ 0 as a string, e.g. \"1\"",
            ));
        }
    }
    Ok(())
}

/// The run folder name of a task: its name, or a task file's stem.
fn task_label(task: &str) -> String {
    Path::new(task)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| task.to_string())
}

/// Reads, checks and expands a plan. Every error names the file, the field and what was expected;
/// nothing is written or submitted before this succeeds.
pub fn load(path: &Path) -> Result<LoadedPlan> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the sweep plan {}", path.display()))?;
    let plan: Plan = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().trim_end()))?;
    let base = path
        .parent()
        .map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        })
        .unwrap_or(Path::new("."));
    let base =
        std::fs::canonicalize(base).with_context(|| format!("the folder of {}", path.display()))?;
    let file = path;

    if plan.tasks.is_empty() {
        bail!(
            "{}: tasks = []: expected at least one task name ({}) or task .toml file",
            file.display(),
            haic_env::config::task_names()
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if plan.seeds.is_empty() {
        bail!("{}: seeds = []: expected at least one seed", file.display());
    }
    let mut seen = std::collections::BTreeSet::new();
    for (i, s) in plan.seeds.iter().enumerate() {
        if !seen.insert(*s) {
            return Err(err_field(
                file,
                &format!("seeds[{i}]"),
                &s.to_string(),
                "each seed once",
            ));
        }
    }
    for (i, s) in plan.stages.iter().enumerate() {
        if !STAGES.contains(&s.as_str()) {
            return Err(err_field(
                file,
                &format!("stages[{i}]"),
                &format!("{s:?}"),
                "one of teacher, distill, finetune",
            ));
        }
    }
    let chains: [&[&str]; 5] = [
        &["teacher"],
        &["distill"],
        &["teacher", "distill"],
        &["distill", "finetune"],
        &["teacher", "distill", "finetune"],
    ];
    if !chains
        .iter()
        .any(|c| c.iter().copied().eq(plan.stages.iter().map(String::as_str)))
    {
        bail!(
            "{}: stages = {:?}: expected a chain in order: [\"teacher\"], [\"distill\"], [\"teacher\", \"distill\"], [\"distill\", \"finetune\"] or [\"teacher\", \"distill\", \"finetune\"] (finetune starts from a distill run)",
            file.display(),
            plan.stages
        );
    }
    let has_distill = plan.stages.iter().any(|s| s == "distill");
    let shared_teacher = match &plan.teacher {
        None => None,
        Some(t) => {
            let shown = format!("{:?}", t.display().to_string());
            if plan.stages[0] != "distill" {
                return Err(err_field(file, "teacher", &shown, &format!("no teacher key when the chain trains its own teacher: the stages must start with \"distill\" (stages = {:?})", plan.stages)));
            }
            let path = if t.is_absolute() {
                t.clone()
            } else {
                base.join(t)
            };
            let lc = haic_learn::LoadedCheckpoint::open(&path).map_err(|e| {
                err_field(
                    file,
                    "teacher",
                    &shown,
                    &format!("a teacher run folder, checkpoints folder or .bin checkpoint ({e})"),
                )
            })?;
            if lc.meta.ppo.priv_encoder.is_none() {
                return Err(err_field(file, "teacher", &shown, &format!("a teacher with the privileged encoder (trained with --priv-encoder on); {} has none", lc.path.display())));
            }
            if lc.meta.stage1.is_some() || lc.meta.stage2.is_some() {
                return Err(err_field(
                    file,
                    "teacher",
                    &shown,
                    &format!(
                        "a teacher run; {} is a stage-1 or stage-2 run",
                        lc.path.display()
                    ),
                ));
            }
            Some((path.display().to_string(), lc.meta.state.iteration))
        }
    };
    let variants = plan.variants.clone().unwrap_or_else(|| {
        vec![if has_distill {
            "haic".into()
        } else {
            "teacher".into()
        }]
    });
    if variants.is_empty() {
        bail!(
            "{}: variants = []: expected at least one variant (or leave it out)",
            file.display()
        );
    }
    for (i, v) in variants.iter().enumerate() {
        let field = format!("variants[{i}]");
        if WM_VARIANTS.contains(&v.as_str()) {
            if !has_distill {
                return Err(err_field(file, &field, &format!("{v:?}"), "a world-model variant goes with a distill stage; with stages = [\"teacher\"] use `teacher` or `hdmi_star`"));
            }
        } else if TEACHER_VARIANTS.contains(&v.as_str()) {
            if plan.stages != ["teacher"] {
                return Err(err_field(file, &field, &format!("{v:?}"), "the baselines `teacher` and `hdmi_star` are a teacher stage alone (stages = [\"teacher\"])"));
            }
        } else {
            return Err(err_field(
                file,
                &field,
                &format!("{v:?}"),
                "one of proprio, vec_pose, vec_dyn, geo_pose, haic, rma, teacher, hdmi_star",
            ));
        }
        if variants[..i].contains(v) {
            return Err(err_field(
                file,
                &field,
                &format!("{v:?}"),
                "each variant once",
            ));
        }
    }
    check_overrides(file, "train", &plan.train)?;
    for (name, o) in [
        ("teacher", &plan.stage.teacher),
        ("distill", &plan.stage.distill),
        ("finetune", &plan.stage.finetune),
    ] {
        if let Some(o) = o {
            if !plan.stages.iter().any(|s| s == name) {
                bail!(
                    "{}: [stage.{name}]: this plan has no {name} stage (stages = {:?})",
                    file.display(),
                    plan.stages
                );
            }
            check_overrides(file, &format!("stage.{name}"), o)?;
        }
    }
    let sl = &plan.slurm;
    if sl.time_minutes == 0 {
        return Err(err_field(
            file,
            "slurm.time_minutes",
            "0",
            "at least 1 minute",
        ));
    }
    if sl.cpus_per_task == 0 {
        return Err(err_field(file, "slurm.cpus_per_task", "0", "at least 1"));
    }
    if sl.signal_seconds == 0 || sl.signal_seconds > 65535 {
        return Err(err_field(
            file,
            "slurm.signal_seconds",
            &sl.signal_seconds.to_string(),
            "1 to 65535 seconds",
        ));
    }
    if u64::from(sl.signal_seconds) >= sl.time_minutes * 60 {
        return Err(err_field(
            file,
            "slurm.signal_seconds",
            &sl.signal_seconds.to_string(),
            &format!("less than the time limit ({} s)", sl.time_minutes * 60),
        ));
    }
    if sl.max_running == Some(0) {
        return Err(err_field(file, "slurm.max_running", "0", "at least 1"));
    }
    for (i, e) in sl.extra.iter().enumerate() {
        if !e.starts_with("--") || e.contains('\n') {
            return Err(err_field(
                file,
                &format!("slurm.extra[{i}]"),
                &format!("{e:?}"),
                "one sbatch option on one line starting with `--`",
            ));
        }
    }
    for (k, v) in [
        ("slurm.partition", &sl.partition),
        ("slurm.account", &sl.account),
        ("slurm.qos", &sl.qos),
    ] {
        if let Some(v) = v {
            if v.is_empty() || v.chars().any(|c| c.is_whitespace()) {
                return Err(err_field(
                    file,
                    k,
                    &format!("{v:?}"),
                    "a name without spaces",
                ));
            }
        }
    }

    // Tasks: each one built as `haic train` would build it (clip included).
    let data = plan.data.as_ref().map(|d| {
        if d.is_absolute() {
            d.clone()
        } else {
            base.join(d)
        }
    });
    let data_root = data
        .clone()
        .unwrap_or_else(haic_env::spec::default_data_root);
    let mut tasks = Vec::new();
    for (i, t) in plan.tasks.iter().enumerate() {
        let task = if haic_env::config::is_task_file(t) {
            let p = Path::new(t);
            let p = if p.is_absolute() {
                p.to_path_buf()
            } else {
                base.join(p)
            };
            p.display().to_string()
        } else {
            t.clone()
        };
        haic_env::TaskSpec::builtin(&task, &data_root).map_err(|e| {
            anyhow::anyhow!(
                "{}: tasks[{i}] = {t:?}: {e}; expected a shipped task ({}) or a task .toml file",
                file.display(),
                haic_env::config::task_names()
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        let label = task_label(&task);
        if tasks.iter().any(|(l, _): &(String, String)| *l == label) {
            return Err(err_field(
                file,
                &format!("tasks[{i}]"),
                &format!("{t:?}"),
                &format!("tasks with distinct names (another task is also called `{label}`)"),
            ));
        }
        tasks.push((label, task));
    }

    // Expansion: chain = task × variant × seed; one run per stage of the chain.
    let mut runs = Vec::new();
    let mut index = 0;
    for (label, task) in &tasks {
        for v in &variants {
            for &seed in &plan.seeds {
                let mut prev: Option<String> = None;
                for stage in &plan.stages {
                    let table = match stage.as_str() {
                        "teacher" => &plan.stage.teacher,
                        "distill" => &plan.stage.distill,
                        _ => &plan.stage.finetune,
                    };
                    let o = plan.train.merged(&table.clone().unwrap_or_default());
                    if o.iterations.is_none() && o.minutes.is_none() {
                        bail!("{}: [train] / [stage.{stage}]: neither iterations nor minutes is set for the {stage} stage: expected one of them", file.display());
                    }
                    if o.iterations.is_some() && o.minutes.is_some() {
                        bail!("{}: [train] / [stage.{stage}]: both iterations and minutes are set for the {stage} stage: expected one of them (set the other in the stage's table only)", file.display());
                    }
                    if o.distill_loss.is_some() && stage != "distill" {
                        bail!("{}: distill_loss is set for the {stage} stage: expected it in [stage.distill] only", file.display());
                    }
                    if stage == "distill" && o.priv_encoder.as_deref() == Some("off") {
                        bail!("{}: priv_encoder = \"off\" for the distill stage: expected \"on\" (stage 1 regresses the teacher's privileged feature)", file.display());
                    }
                    let mut o = o;
                    if stage == "teacher" && has_distill {
                        // Stage 1 regresses the teacher's privileged feature.
                        if o.priv_encoder.as_deref() == Some("off")
                            || o.actor_obs.as_deref() == Some("policy")
                        {
                            bail!("{}: the teacher stage before distill has priv_encoder = \"off\" or actor_obs = \"policy\": expected the privileged encoder on (stage 1 regresses the teacher's privileged feature)", file.display());
                        }
                        o.priv_encoder = Some("on".into());
                    }
                    let name = format!("{label}__{stage}__{v}__s{seed}");
                    let mut flags = vec!["--stage".to_string(), stage.clone()];
                    let mut push = |k: &str, val: Option<String>| {
                        if let Some(val) = val {
                            flags.push(k.to_string());
                            flags.push(val);
                        }
                    };
                    push("--envs", o.envs.map(|x| x.to_string()));
                    push("--mini-batches", o.mini_batches.map(|x| x.to_string()));
                    push(
                        "--checkpoint-every",
                        o.checkpoint_every.map(|x| x.to_string()),
                    );
                    push(
                        "--keep-checkpoints",
                        o.keep_checkpoints.map(|x| x.to_string()),
                    );
                    push("--eval-every", o.eval_every.map(|x| x.to_string()));
                    push("--init-std", o.init_std.map(|x| x.to_string()));
                    push("--actor-obs", o.actor_obs.clone());
                    push("--residual", o.residual.clone());
                    push("--start-sampling", o.start_sampling.clone());
                    push("--priv-encoder", o.priv_encoder.clone());
                    push("--distill-loss", o.distill_loss.clone());
                    push("--gravity-ff", o.gravity_ff.clone());
                    push(
                        "--grip-ff",
                        o.grip_ff.map(|n| {
                            if n == 0.0 {
                                "off".to_string()
                            } else {
                                n.to_string()
                            }
                        }),
                    );
                    push("--step-mask", o.step_mask.clone());
                    push("--data", data.as_ref().map(|d| d.display().to_string()));
                    flags.push("--seed".into());
                    flags.push(seed.to_string());
                    if (stage == "distill" && WM_VARIANTS.contains(&v.as_str())) || v == "hdmi_star"
                    {
                        flags.push("--variant".into());
                        flags.push(v.clone());
                    }
                    let fresh = vec!["--task".to_string(), task.clone()];
                    runs.push(RunSpec {
                        name: name.clone(),
                        task: task.clone(),
                        stage: stage.clone(),
                        variant: v.clone(),
                        seed,
                        index,
                        after: prev.clone(),
                        teacher: if prev.is_none() {
                            shared_teacher.as_ref().map(|t| t.0.clone())
                        } else {
                            None
                        },
                        teacher_iteration: if prev.is_none() {
                            shared_teacher.as_ref().map(|t| t.1)
                        } else {
                            None
                        },
                        iterations: o.iterations,
                        minutes: o.minutes,
                        threads: o.threads,
                        flags,
                        fresh_flags: fresh,
                    });
                    prev = Some(name);
                }
                index += 1;
            }
        }
    }
    Ok(LoadedPlan {
        path: path.to_path_buf(),
        plan,
        runs,
    })
}
