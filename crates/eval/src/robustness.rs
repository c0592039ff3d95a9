//! The paper's robustness study: a policy evaluated under one perturbation at a time, everything
//! else at `haic eval --physics nominal` (every randomized parameter at the middle of its training
//! range, the action delay included; no pushes, no observation noise), episodes from frame 0.
//!
//! Each value of an [`Axis`] becomes a task config whose randomization is the task's collapsed to
//! its middle ([`haic_env::TaskConfig::make_mid_range`]) except the one range, set to `[v, v]` (or, for pushes, `events.push` with the force fraction
//! `[v, v]`); `terrain_yaw` turns the terrain of the clip's scene instead. `DIR/robustness.csv` holds one row per checkpoint and value; `DIR/robustness.png`
//! plots success rate, E_mpbpe and E_mpope against the value, one row of panels per checkpoint.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use haic_core::math::{quat_from_axis_angle, quat_mul, quat_normalize};
use haic_core::metrics::MetricSummary;
use haic_core::motion::MotionClip;
use haic_core::robot::NUM_TRACKED_BODIES;
use haic_env::{TaskConfig, TaskSpec};
use haic_learn::policy::run_episodes;

use crate::EvalError;

/// One perturbation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Object size, × the compiled size (box, cart, skateboard).
    ObjectScale,
    /// Object mass, kg (box; cart deck; skateboard deck).
    ObjectMass,
    /// Action delay, ms.
    ActionDelayMs,
    /// Pushes on the robot, fraction of its weight (the task's push timing).
    PushForce,
    /// Foot–ground friction coefficient (static and dynamic).
    Friction,
    /// The terrain (slope, stair, platform) turned about the vertical through its origin,
    /// degrees; the reference motion is not turned.
    TerrainYaw,
}

/// Every axis with its name.
pub const AXES: [(&str, Axis); 6] = [
    ("object_scale", Axis::ObjectScale),
    ("object_mass", Axis::ObjectMass),
    ("action_delay_ms", Axis::ActionDelayMs),
    ("push_force", Axis::PushForce),
    ("friction", Axis::Friction),
    ("terrain_yaw", Axis::TerrainYaw),
];

impl Axis {
    /// Parses a name of [`AXES`].
    ///
    /// # Errors
    /// An unknown name (the message lists the known ones).
    pub fn parse(s: &str) -> Result<Self, EvalError> {
        crate::names::parse(&AXES, "axis", s)
    }
    /// The name.
    pub fn as_str(self) -> &'static str {
        crate::names::name(&AXES, self)
    }
    /// The unit of its values.
    pub fn unit(self) -> &'static str {
        match self {
            Axis::ObjectScale => "x",
            Axis::ObjectMass => "kg",
            Axis::ActionDelayMs => "ms",
            Axis::PushForce => "x body weight",
            Axis::Friction => "mu",
            Axis::TerrainYaw => "deg",
        }
    }

    /// The task `base` with this axis at `v` and everything else nominal: [`Axis::apply`] on its
    /// config, and for [`Axis::TerrainYaw`] its clip's static bodies turned (the scene places
    /// terrain from the clip's frame 0).
    ///
    /// # Errors
    /// As [`Axis::apply`]; a `terrain_yaw` on a task without terrain; the task failing to build.
    pub fn spec(self, v: f64, base: &TaskSpec) -> Result<TaskSpec, EvalError> {
        let mut cfg = base.cfg.clone();
        self.apply(v, &mut cfg)?;
        let mut clip = (*base.clip).clone();
        if self == Axis::TerrainYaw {
            let terrain: Vec<usize> = base
                .objects
                .iter()
                .filter(|o| !o.asset.is_dynamic())
                .map(|o| NUM_TRACKED_BODIES + o.index)
                .collect();
            if terrain.is_empty() {
                return Err(EvalError::invalid(
                    "terrain_yaw",
                    format!(
                        "task `{}` has no terrain (slope, stair or platform)",
                        base.name
                    ),
                ));
            }
            let turn = quat_from_axis_angle([0.0, 0.0, 1.0], v.to_radians());
            let mut parts = clip.into_parts();
            let nb = parts.body_names.len();
            for t in 0..parts.num_frames {
                for &b in &terrain {
                    let q = &mut parts.body_quat_w[t * nb + b];
                    *q = quat_normalize(quat_mul(turn, *q));
                }
            }
            clip = MotionClip::from_parts(parts)
                .map_err(|e| EvalError::invalid("terrain_yaw", e.to_string()))?;
        }
        Ok(TaskSpec::new(&base.name, cfg, clip)?)
    }

    /// Makes `cfg` nominal except this axis at `v` (nominal only, for [`Axis::TerrainYaw`], which
    /// changes the clip: see [`Axis::spec`]).
    ///
    /// # Errors
    /// A value outside what the axis allows (negative sizes, masses, delays, forces, friction).
    pub fn apply(self, v: f64, cfg: &mut TaskConfig) -> Result<(), EvalError> {
        let min = match self {
            Axis::ObjectScale | Axis::Friction => f64::MIN_POSITIVE,
            Axis::TerrainYaw => -180.0,
            _ => 0.0,
        };
        if self == Axis::TerrainYaw && v > 180.0 {
            return Err(EvalError::invalid(
                self.as_str(),
                format!("expected degrees in [-180, 180], found {v}"),
            ));
        }
        if !(v.is_finite() && v >= min) {
            return Err(EvalError::invalid(
                self.as_str(),
                format!("expected a finite value ≥ {min}, found {v}"),
            ));
        }
        // Everything but the axis at `haic eval`'s nominal: the middle of its training range.
        cfg.make_mid_range();
        let mut dr = cfg.randomization.clone();
        match self {
            Axis::ObjectScale => {
                dr.box_scale = [v, v];
                dr.cart_scale = [v, v];
                dr.skateboard_scale = [v, v];
            }
            Axis::ObjectMass => {
                dr.object_mass_enabled = true;
                dr.box_mass_kg = [v, v];
                dr.cart_body_mass_kg = [v, v];
                dr.skateboard_body_mass_kg = [v, v];
                // The wheels keep their compiled masses.
                dr.cart_wheel_mass_kg = [0.25, 0.25];
                dr.skateboard_wheel_mass_kg = [0.15, 0.15];
            }
            Axis::ActionDelayMs => dr.action_delay_ms = [v, v],
            Axis::PushForce => {
                cfg.events.push = v > 0.0;
                cfg.events.push_force_fraction = [v, v];
            }
            Axis::Friction => {
                dr.foot_friction_enabled = true;
                dr.foot_static_friction = [v, v];
                dr.foot_dynamic_friction = [v, v];
            }
            Axis::TerrainYaw => {}
        }
        cfg.randomization = dr;
        Ok(())
    }
}

/// A sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Checkpoints (files or run folders), one curve each.
    pub checkpoints: Vec<PathBuf>,
    /// Task name or `.toml`; `None` = each checkpoint's own.
    pub task: Option<String>,
    /// Clip data root.
    pub data_root: PathBuf,
    /// The axis.
    pub axis: Axis,
    /// Its values.
    pub values: Vec<f64>,
    /// Episodes per value.
    pub episodes: usize,
    /// Episodes side by side.
    pub parallel: usize,
    /// Env seed.
    pub seed: u64,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Output folder.
    pub out: PathBuf,
}

/// One point of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// Checkpoint label (its file or folder name).
    pub checkpoint: String,
    /// The axis value.
    pub value: f64,
    /// Episodes run.
    pub episodes: usize,
    /// Fraction of successful episodes.
    pub success_rate: f64,
    /// E_mpbpe mean and std, mm.
    pub mpbpe_mm: (f64, f64),
    /// E_mpope mean and std, mm (NaN without objects).
    pub mpope_mm: (f64, f64),
    /// Mean episode length, control steps.
    pub mean_length: f64,
}

fn stat(m: &MetricSummary, name: &str) -> (f64, f64) {
    m.get(name)
        .map_or((f64::NAN, f64::NAN), |s| (s.mean, s.std))
}

/// Runs the sweep and writes `robustness.csv` and `robustness.png` into `o.out`.
///
/// # Errors
/// Checkpoint, task or I/O problems; no checkpoint or no value.
pub fn sweep(o: &SweepOptions) -> Result<Vec<SweepRow>, EvalError> {
    if o.checkpoints.is_empty() || o.values.is_empty() || o.episodes == 0 {
        return Err(EvalError::invalid(
            "sweep",
            "give at least one checkpoint, one value and one episode",
        ));
    }
    let threads = haic_learn::threads::resolve_threads(o.threads);
    let mut rows = Vec::new();
    for ck in &o.checkpoints {
        let (lc, base) =
            haic_learn::checkpoint::open_for_task(ck, o.task.as_deref(), &o.data_root)?;
        // The student of a stage-1/2 checkpoint, else its teacher.
        let mut policy = haic_learn::load_policy(&lc, haic_learn::EvalActor::Auto, threads)?;
        let skate = haic_env::is_skateboard(&base);
        for &v in &o.values {
            let spec = Arc::new(o.axis.spec(v, &base)?);
            let (infos, records) = run_episodes(
                policy.as_mut(),
                &spec,
                o.episodes,
                o.parallel,
                o.seed,
                threads,
            )?;
            let m = MetricSummary::from_episodes(&records);
            let n = infos.len() as f64;
            rows.push(SweepRow {
                checkpoint: crate::names::checkpoint_label(ck),
                value: v,
                episodes: infos.len(),
                success_rate: infos
                    .iter()
                    .filter(|e| haic_env::episode_success(e, skate))
                    .count() as f64
                    / n,
                mpbpe_mm: stat(&m, "E_mpbpe"),
                mpope_mm: stat(&m, "E_mpope"),
                mean_length: infos.iter().map(|e| e.length as f64).sum::<f64>() / n,
            });
        }
    }
    std::fs::create_dir_all(&o.out).map_err(|e| EvalError::io(&o.out, e))?;
    let csv = o.out.join("robustness.csv");
    std::fs::write(&csv, to_csv(o.axis, &rows)).map_err(|e| EvalError::io(&csv, e))?;
    let png = o.out.join("robustness.png");
    std::fs::write(&png, plot(o.axis, &rows)).map_err(|e| EvalError::io(&png, e))?;
    Ok(rows)
}

/// The CSV of a sweep (header line, then one row per checkpoint and value; NaN → empty cell).
pub fn to_csv(axis: Axis, rows: &[SweepRow]) -> String {
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v:.6}")
        } else {
            String::new()
        }
    };
    let mut s = String::from("checkpoint,axis,value,episodes,success_rate,E_mpbpe_mm,E_mpbpe_std_mm,E_mpope_mm,E_mpope_std_mm,mean_episode_length\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            r.checkpoint.replace(',', "_"),
            axis.as_str(),
            r.value,
            r.episodes,
            f(r.success_rate),
            f(r.mpbpe_mm.0),
            f(r.mpbpe_mm.1),
            f(r.mpope_mm.0),
            f(r.mpope_mm.1),
            f(r.mean_length)
        );
    }
    s
}

/// The PNG of a sweep: three panels (success rate, E_mpbpe, E_mpope against the value), one
/// curve per checkpoint.
pub fn plot(axis: Axis, rows: &[SweepRow]) -> Vec<u8> {
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.checkpoint.as_str()) {
            names.push(&r.checkpoint);
        }
    }
    let (pw, ph) = (360usize, 270usize);
    let mut c = haic_learn::plot::Canvas::new(3 * pw, ph, [255, 255, 255]);
    type Metric = fn(&SweepRow) -> f64;
    let metrics: [(&str, Metric); 3] = [
        ("success rate", |r| r.success_rate),
        ("E_mpbpe (mm)", |r| r.mpbpe_mm.0),
        ("E_mpope (mm)", |r| r.mpope_mm.0),
    ];
    for (j, (t, f)) in metrics.iter().enumerate() {
        let series: Vec<crate::plot::Series> = names
            .iter()
            .map(|n| crate::plot::Series {
                name: n,
                points: rows
                    .iter()
                    .filter(|r| r.checkpoint == *n)
                    .map(|r| (r.value, f(r)))
                    .collect(),
            })
            .collect();
        let title = format!("{t} vs {} ({})", axis.as_str(), axis.unit());
        crate::plot::panel(
            &mut c,
            (j * pw, 0, pw, ph),
            &title,
            &series,
            (j == 0).then_some((0.0, 1.0)),
        );
    }
    c.to_png()
}
