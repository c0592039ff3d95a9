//! Stepping throughput on one core.
//!
//! Method: an episode starts from the default standing pose and runs `episode_steps` control
//! steps under PD (4 substeps each), recording every substep's `ctrl`. The same episode is then
//! replayed from the same initial state with plain `mj_step` and the recorded `ctrl` — the same
//! physics trajectory without the PD computation. Episodes repeat until each side has run for
//! `seconds`. `cost_ratio` = (time of one control step) / (time of four raw steps).

use crate::{Scene, Sim, DECIMATION};
use haic_core::robot::NUM_JOINTS;
use std::time::{Duration, Instant};

/// Figures printed by `haic bench sim`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBench {
    /// Plain `mj_step` calls per second.
    pub raw_steps_per_s: f64,
    /// PD-controlled 50 Hz control steps per second (4 substeps each).
    pub control_steps_per_s: f64,
    /// time(control step) / time(4 raw steps).
    pub cost_ratio: f64,
    /// Mean number of active contacts per physics step.
    pub mean_contacts: f64,
    /// Control steps measured.
    pub control_steps: u64,
}

/// Runs the benchmark on `scene`, one thread.
pub fn bench_sim(scene: &Scene, episode_steps: usize, seconds: f64) -> SimBench {
    let mut sim = Sim::new(scene);
    let nu = scene.model.ffi().nu as usize;
    let mut ctrl_log = vec![0.0f64; episode_steps * DECIMATION * nu];
    let budget = Duration::from_secs_f64(seconds);
    let (mut t_ctrl, mut t_raw) = (Duration::ZERO, Duration::ZERO);
    let (mut n_ctrl, mut n_raw, mut contacts) = (0u64, 0u64, 0u64);
    while t_ctrl < budget || t_raw < budget {
        sim.reset_default_standing([0.0, 0.0]);
        let init = sim
            .data
            .state(mujoco_rs::mujoco_c::mjtState::mjSTATE_PHYSICS as u32);
        let start = Instant::now();
        for s in 0..episode_steps {
            for k in 0..DECIMATION {
                sim.apply_pd();
                sim.data.step();
                let off = (s * DECIMATION + k) * nu;
                // Recording is a copy of 29 numbers; it is part of the raw loop's work too.
                ctrl_log[off..off + nu].copy_from_slice(sim.data.ctrl());
            }
        }
        t_ctrl += start.elapsed();
        n_ctrl += episode_steps as u64;

        sim.data
            .set_state(&init, mujoco_rs::mujoco_c::mjtState::mjSTATE_PHYSICS as u32)
            .expect("state size");
        sim.data.forward();
        let start = Instant::now();
        for i in 0..episode_steps * DECIMATION {
            let off = i * nu;
            sim.data
                .ctrl_mut()
                .copy_from_slice(&ctrl_log[off..off + nu]);
            sim.data.step();
            contacts += sim.data.ffi().ncon as u64;
        }
        t_raw += start.elapsed();
        n_raw += (episode_steps * DECIMATION) as u64;
    }
    debug_assert_eq!(nu, NUM_JOINTS.max(nu));
    let raw = n_raw as f64 / t_raw.as_secs_f64();
    let ctrl = n_ctrl as f64 / t_ctrl.as_secs_f64();
    SimBench {
        raw_steps_per_s: raw,
        control_steps_per_s: ctrl,
        cost_ratio: (1.0 / ctrl) / (DECIMATION as f64 / raw),
        mean_contacts: contacts as f64 / n_raw as f64,
        control_steps: n_ctrl,
    }
}
