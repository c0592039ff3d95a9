//! `haic stand`: the G1 holding its default pose under the paper's PD gains, unaided.
//!
//! The paper's ankle gains (k_p = 28.5 N·m/rad) are far below what passive standing needs
//! (m·g·h ≈ 33 kg · 9.81 · 0.7 m ≈ 230 N·m/rad), so the robot is expected to sag and tip over
//! within a few seconds; this command reports how and when.

use anyhow::{Context, Result};
use haic_sim::{Scene, Sim, DECIMATION};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

pub fn run(seconds: f64, out: &Path, json: bool) -> Result<()> {
    let scene = Scene::g1_flat()?;
    let mut sim = Sim::new(&scene);
    let z0 = sim.reset_default_standing([0.0, 0.0]);
    let dt = scene.model.opt().timestep * DECIMATION as f64;
    let steps = (seconds / dt).round() as usize;
    let mut csv = String::from("time_s,pelvis_height_m,left_foot_force_n,right_foot_force_n\n");
    let mut rows = Vec::new();
    let mut fell_at = None;
    let start = Instant::now();
    for s in 0..steps {
        sim.control_step()?;
        let t = (s + 1) as f64 * dt;
        let h = sim.pelvis_height();
        let f = sim.foot_contact_forces();
        csv.push_str(&format!("{t:.3},{h:.4},{:.1},{:.1}\n", f[0], f[1]));
        if fell_at.is_none() && h < 0.5 {
            fell_at = Some(t);
        }
        if (s + 1) % 25 == 0 {
            rows.push((t, h, f));
        }
    }
    let wall = start.elapsed().as_secs_f64();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let path = out.join("stand.csv");
    let tmp = out.join(".stand.csv.tmp");
    {
        let mut f =
            std::fs::File::create(&tmp).with_context(|| format!("writing {}", tmp.display()))?;
        f.write_all(csv.as_bytes())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
    let weight = scene.model.totalmass() * 9.81;
    if json {
        let v = serde_json::json!({
            "initial_pelvis_height_m": z0,
            "final_pelvis_height_m": sim.pelvis_height(),
            "fell_at_s": fell_at,
            "control_steps": steps,
            "control_steps_per_s": steps as f64 / wall,
            "weight_n": weight,
            "csv": path,
        });
        println!("{v}");
    } else {
        println!("G1 holding the default pose under the paper's PD gains (flat ground, no policy)");
        println!(
            "{:>7} {:>10} {:>10} {:>10}",
            "t [s]", "pelvis [m]", "L foot [N]", "R foot [N]"
        );
        println!("{:>7.2} {:>10.3} {:>10} {:>10}", 0.0, z0, "-", "-");
        for (t, h, f) in rows {
            println!("{t:>7.2} {h:>10.3} {:>10.1} {:>10.1}", f[0], f[1]);
        }
        println!("robot weight {weight:.1} N; ankle kp 28.5 N·m/rad is far below m·g·h ≈ 230 N·m/rad, so it cannot stand unaided");
        match fell_at {
            Some(t) => println!("pelvis below 0.5 m (fallen) at t = {t:.2} s"),
            None => println!("pelvis stayed above 0.5 m for the whole {seconds} s"),
        }
        println!(
            "{steps} control steps in {wall:.3} s wall = {:.0} control steps/s (one core)",
            steps as f64 / wall
        );
        println!("per-step log: {}", path.display());
    }
    Ok(())
}
