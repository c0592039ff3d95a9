//! `haic motion …`: reference clips.

use anyhow::{Context, Result};
use clap::Subcommand;
use haic_core::motion::MotionClip;
use haic_sim::clip::{check_clip, CheckConfig, ClipCheck, ClipScene, Stat};
use serde_json::{json, Value};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum MotionWhat {
    /// Pose robot and objects at every frame of a clip in its scene and report penetrations,
    /// foot heights, contact labels recomputed by the paper's rules, and FK consistency.
    Check {
        /// Clip folder (holding motion.npz and meta.json).
        clip: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

fn stat(s: Stat) -> Value {
    json!({"max": r6(s.max), "mean": r6(s.mean)})
}
fn r6(x: f64) -> Value {
    if x.is_finite() {
        json!((x * 1e6).round() / 1e6)
    } else {
        Value::Null
    }
}

/// The JSON of a check (keys documented in the README).
pub fn check_json(name: &str, c: &ClipCheck) -> Value {
    json!({
        "clip": name,
        "frames": c.frames,
        "max_penetration_m": r6(c.penetration.max),
        "mean_penetration_m": r6(c.penetration.mean),
        "ground_penetration_m": stat(c.ground_penetration),
        "object_penetration_m": stat(c.object_penetration),
        "object_ground_penetration_m": stat(c.object_ground_penetration),
        "foot_height_min_m": [r6(c.foot_height_min_m[0]), r6(c.foot_height_min_m[1])],
        "foot_height_in_contact_mean_m": [r6(c.foot_height_in_contact_mean_m[0]), r6(c.foot_height_in_contact_mean_m[1])],
        "foot_contact_agreement": c.foot_contact_agreement.map(r6),
        "body_contact_agreement": c.body_contact_agreement.map(r6),
        "object_contact_agreement": c.object_contact_agreement.map(r6),
        "object_contact_hand_distance_m": c.object_contact_hand_distance_m.map(r6),
        "fk_position_error_m": stat(c.fk_position_error),
        "static_body_drift_m": r6(c.static_body_drift_m),
        "worst_ground_contact": c.worst_ground_contact.as_ref().map(|(t, a, b)| json!({"frame": t, "robot_geom": a, "other_geom": b})),
        "passed": c.failures.is_empty(),
        "failures": c.failures,
    })
}

pub fn run(what: MotionWhat) -> Result<bool> {
    match what {
        MotionWhat::Check { clip, json } => {
            let name = clip.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "clip".into());
            let m = MotionClip::load(&clip)?;
            let cs = ClipScene::new(&format!("haic_{name}"), &m).with_context(|| format!("scene for {}", clip.display()))?;
            let c = check_clip(&cs, &m, &CheckConfig::default());
            let v = check_json(&name, &c);
            if json {
                println!("{v}");
            } else {
                println!("{}", serde_json::to_string_pretty(&v)?);
            }
            Ok(c.failures.is_empty())
        }
    }
}
