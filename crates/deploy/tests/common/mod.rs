//! Shared test helpers: a valid G1 state with chosen joint positions, tilt and buttons.
#![allow(dead_code)]

use haic_deploy::{Buttons, LowState, RemoteState};

/// A CRC-valid state: joints at `q` (29, rest 0), pelvis tilted `tilt_rad` about x, `buttons` held.
pub fn state(q: &[f32; 29], tilt_rad: f32, buttons: Buttons) -> LowState {
    let mut s = LowState {
        mode_machine: 5,
        tick: 1,
        ..Default::default()
    };
    s.imu_state.quaternion = [(tilt_rad / 2.0).cos(), (tilt_rad / 2.0).sin(), 0.0, 0.0];
    for (m, &v) in s.motor_state.iter_mut().zip(q) {
        m.q = v;
    }
    s.wireless_remote = RemoteState {
        buttons,
        ..Default::default()
    }
    .encode();
    s.set_crc();
    s
}

pub fn upright(q: &[f32; 29]) -> LowState {
    state(q, 0.0, Buttons::NONE)
}
