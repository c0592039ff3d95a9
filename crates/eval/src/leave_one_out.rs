//! Which part of the table protocol costs a policy its success: the protocol (the training
//! randomization, pushes and observation noise) run again with one [`Group`] of it held, one
//! group at a time — its ranges at their middle, the pushes off, the noise zero — then with every
//! group held, which is the nominal diagnostic (`haic eval --physics nominal`,
//! [`TaskConfig::make_mid_range`]; tested). The complement of [`crate::robustness`], which starts
//! from the nominal diagnostic and perturbs one axis.
//!
//! `haic robustness --leave-one-out` writes `DIR/leave_one_out.csv` (one row per checkpoint and
//! held group: success rate, mean length, E_mpbpe, E_mpope, endings) and `DIR/leave_one_out.md`
//! (the same as a table, with each row's change of success rate against the protocol's). Every row
//! runs the same seeded episodes (`seed`, `seed + 1`, …), so a difference between two rows comes
//! from what was held, not from other draws of the rest.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use haic_env::TaskConfig;
use haic_learn::{EvalActor, EvalReport, Physics};

use crate::evaluate::{evaluate_edited, EvalOptions};
use crate::EvalError;

/// One part of the training randomization and events, held as a whole.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// The action delay (paper: 40–120 ms).
    ActionDelay,
    /// The pushes on the robot (events.push).
    Pushes,
    /// The observation noise of the policy's inputs (every `noise_*`).
    ObservationNoise,
    /// The robot's body: link masses, centre-of-mass offsets, foot friction.
    RobotBody,
    /// The actuation: joint encoder offsets, motor kp and kd scales.
    Actuation,
    /// The objects: surface friction and restitution, masses, wheel joints, scales.
    ObjectProperties,
    /// The terrain's scale.
    Terrain,
}

/// Every group with its name, in the order the rows are written.
pub const GROUPS: [(&str, Group); 7] = [
    ("action_delay", Group::ActionDelay),
    ("pushes", Group::Pushes),
    ("observation_noise", Group::ObservationNoise),
    ("robot_body", Group::RobotBody),
    ("actuation", Group::Actuation),
    ("object_properties", Group::ObjectProperties),
    ("terrain", Group::Terrain),
];

impl Group {
    /// Parses a name of [`GROUPS`].
    ///
    /// # Errors
    /// An unknown name (the message lists the known ones).
    pub fn parse(s: &str) -> Result<Self, EvalError> {
        crate::names::parse(&GROUPS, "group", s)
    }

    /// The name.
    pub fn as_str(self) -> &'static str {
        crate::names::name(&GROUPS, self)
    }

    /// The [`haic_env::randomize::DrConfig`] ranges this group holds at their middle (field
    /// names); empty for the pushes and the noise, which are events and observation settings.
    pub fn ranges(self) -> &'static [&'static str] {
        match self {
            Group::ActionDelay => &["action_delay_ms"],
            Group::Pushes | Group::ObservationNoise => &[],
            Group::RobotBody => &[
                "robot_mass_scale",
                "robot_com_offset_m",
                "foot_static_friction",
                "foot_dynamic_friction",
            ],
            Group::Actuation => &["joint_pos_offset_rad", "kp_scale", "kd_scale"],
            Group::ObjectProperties => &[
                "object_dynamic_friction",
                "object_static_ratio",
                "object_restitution",
                "box_mass_kg",
                "cart_body_mass_kg",
                "cart_wheel_mass_kg",
                "custom_object_mass_scale",
                "skateboard_body_mass_kg",
                "skateboard_wheel_mass_kg",
                "cart_wheel_frictionloss_nm",
                "cart_wheel_damping_nms",
                "skateboard_wheel_armature_kgm2",
                "skateboard_wheel_damping_nms",
                "box_scale",
                "cart_scale",
                "skateboard_scale",
            ],
            Group::Terrain => &["terrain_scale"],
        }
    }

    /// Holds this group in `cfg`: its ranges at their middle, or the pushes off, or every
    /// observation noise at zero. The rest of the randomization is left to be drawn.
    pub fn hold(self, cfg: &mut TaskConfig) {
        match self {
            Group::Pushes => cfg.events.push = false,
            Group::ObservationNoise => cfg.observation.zero_noise(),
            _ => {
                cfg.randomization = cfg
                    .randomization
                    .middle_of(self.ranges())
                    .expect("a group's ranges are DrConfig ranges (tested)");
            }
        }
    }
}

/// What a row holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Held {
    /// Nothing: the table protocol itself.
    Nothing,
    /// One group.
    One(Group),
    /// Every group: the nominal diagnostic.
    Everything,
}

impl Held {
    /// `none`, the group's name, or `all`.
    pub fn as_str(self) -> &'static str {
        match self {
            Held::Nothing => "none",
            Held::One(g) => g.as_str(),
            Held::Everything => "all",
        }
    }
}

/// A leave-one-out study.
#[derive(Clone, Debug)]
pub struct Options {
    /// Checkpoints (files or run folders).
    pub checkpoints: Vec<PathBuf>,
    /// Task name or `.toml`; `None` = each checkpoint's own.
    pub task: Option<String>,
    /// Clip data root.
    pub data_root: PathBuf,
    /// Episodes per row (the table protocol: at least 64).
    pub episodes: usize,
    /// Episodes side by side.
    pub parallel: usize,
    /// Seed of the first episode.
    pub seed: u64,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Output folder.
    pub out: PathBuf,
}

/// One row: a checkpoint under the table protocol with `held` held.
#[derive(Clone, Debug)]
pub struct Row {
    /// Checkpoint label (its run folder and file).
    pub checkpoint: String,
    /// What was held.
    pub held: Held,
    /// The evaluation (schema `haic.eval/2`; its `physics` says `nominal` for [`Held::Everything`]).
    pub report: EvalReport,
}

impl Row {
    /// Mean of a metric of the report, NaN where it has none (E_mpope without objects).
    fn metric(&self, name: &str) -> f64 {
        self.report.metrics.get(name).map_or(f64::NAN, |s| s.mean)
    }
}

/// Evaluates one checkpoint with `held` held ([`evaluate_edited`] under the table protocol, or
/// the nominal diagnostic for [`Held::Everything`]).
///
/// # Errors
/// As [`evaluate_edited`].
pub fn evaluate_held(checkpoint: &Path, held: Held, o: &Options) -> Result<EvalReport, EvalError> {
    let opts = EvalOptions {
        task: o.task.clone(),
        data_root: o.data_root.clone(),
        episodes: o.episodes,
        seed: o.seed,
        threads: o.threads,
        parallel: o.parallel,
        physics: if held == Held::Everything {
            Physics::Nominal
        } else {
            Physics::Randomized
        },
        actor: EvalActor::Auto,
        start_frame: 0,
    };
    evaluate_edited(checkpoint, &opts, &|c: &mut TaskConfig| {
        if let Held::One(g) = held {
            g.hold(c);
        }
    })
}

/// Runs the study (per checkpoint: nothing held, each group held, everything held) and writes
/// `leave_one_out.csv` and `leave_one_out.md` into `o.out`.
///
/// # Errors
/// Checkpoint, task or I/O problems; no checkpoint or no episode.
pub fn run(o: &Options) -> Result<Vec<Row>, EvalError> {
    if o.checkpoints.is_empty() || o.episodes == 0 {
        return Err(EvalError::invalid(
            "leave_one_out",
            "give at least one checkpoint and one episode",
        ));
    }
    let helds: Vec<Held> = std::iter::once(Held::Nothing)
        .chain(GROUPS.iter().map(|(_, g)| Held::One(*g)))
        .chain(std::iter::once(Held::Everything))
        .collect();
    let mut rows = Vec::new();
    for ck in &o.checkpoints {
        for &held in &helds {
            rows.push(Row {
                checkpoint: crate::names::checkpoint_label(ck),
                held,
                report: evaluate_held(ck, held, o)?,
            });
        }
    }
    std::fs::create_dir_all(&o.out).map_err(|e| EvalError::io(&o.out, e))?;
    for (name, text) in [
        ("leave_one_out.csv", to_csv(&rows)),
        ("leave_one_out.md", to_markdown(&rows)),
    ] {
        let p = o.out.join(name);
        std::fs::write(&p, text).map_err(|e| EvalError::io(&p, e))?;
    }
    Ok(rows)
}

/// `fall 3, object ori 2`: the endings, most frequent first (the README's style).
fn endings(e: &BTreeMap<String, usize>) -> String {
    let mut v: Vec<(&String, &usize)> = e.iter().collect();
    v.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    v.iter()
        .map(|(k, n)| format!("{} {n}", k.replace('_', " ")))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The CSV (header, then one row per checkpoint and held group; NaN → empty cell; endings as
/// `name:count` joined by `;`).
pub fn to_csv(rows: &[Row]) -> String {
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v:.6}")
        } else {
            String::new()
        }
    };
    let mut s = String::from(
        "checkpoint,held,physics,episodes,success_rate,mean_episode_length,E_mpbpe_mm,E_mpope_mm,endings\n",
    );
    for r in rows {
        let e: Vec<String> = r
            .report
            .endings
            .iter()
            .map(|(k, n)| format!("{k}:{n}"))
            .collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            r.checkpoint.replace(',', "_"),
            r.held.as_str(),
            r.report.physics.as_str(),
            r.report.episodes,
            f(r.report.success_rate),
            f(r.report.mean_episode_length),
            f(r.metric("E_mpbpe")),
            f(r.metric("E_mpope")),
            e.join(";")
        );
    }
    s
}

/// The Markdown table: per row the held group, success rate and its change against the same
/// checkpoint's protocol row (percentage points), mean length, E_mpbpe, E_mpope and endings.
pub fn to_markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| checkpoint | held at the middle | SR | Δ SR (points) | mean length | E_mpbpe (mm) | E_mpope (mm) | endings |\n|---|---|---|---|---|---|---|---|\n",
    );
    let cell = |v: f64| {
        if v.is_finite() {
            format!("{v:.1}")
        } else {
            "–".into()
        }
    };
    for r in rows {
        let base = rows
            .iter()
            .find(|b| b.checkpoint == r.checkpoint && b.held == Held::Nothing)
            .map_or(f64::NAN, |b| b.report.success_rate);
        let what = match r.held {
            Held::Nothing => "nothing (the table protocol)".to_string(),
            Held::One(g) => format!("`{}`", g.as_str()),
            Held::Everything => "everything (the nominal diagnostic)".to_string(),
        };
        let delta = if r.held == Held::Nothing {
            "–".to_string()
        } else {
            format!("{:+.0}", 100.0 * (r.report.success_rate - base))
        };
        let _ = writeln!(
            s,
            "| {} | {what} | {:.0} % | {delta} | {:.1} | {} | {} | {} |",
            r.checkpoint,
            100.0 * r.report.success_rate,
            r.report.mean_episode_length,
            cell(r.metric("E_mpbpe")),
            cell(r.metric("E_mpope")),
            endings(&r.report.endings)
        );
    }
    s
}
