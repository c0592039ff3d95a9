//! The real-time path allocates nothing: 1000 controller steps (loopback transport, manual
//! clock, remote presses, policy outputs, every FSM mode) under a counting global allocator.

mod common;
mod counting_alloc;

use std::time::Duration;

use haic_core::robot::DEFAULT_JOINT_POS;
use haic_deploy::{loopback, Buttons, Controller, Fsm, FsmConfig, ManualClock, Mode};

use counting_alloc::allocs;

#[test]
fn thousand_ticks_allocate_nothing() {
    let (transport, robot) = loopback();
    let clock = ManualClock::new();
    let mut ctl = Controller::new(
        Fsm::new(FsmConfig {
            move_duration: Duration::from_secs(1),
            ..Default::default()
        })
        .unwrap(),
        transport,
        clock.clone(),
    );
    let q = [0.0f32; 29];
    // Prebuilt states: plain, Start, A, Select, Select+Start.
    let plain = common::upright(&q);
    let press = |b| common::state(&q, 0.0, b);
    let (start, a, select, reset) = (
        press(Buttons::START),
        press(Buttons::A),
        press(Buttons::SELECT),
        press(Buttons::SELECT | Buttons::START),
    );
    let targets: [f32; 29] = DEFAULT_JOINT_POS.map(|v| v as f32 + 0.05);
    let mut modes = [0usize; 5];

    let before = allocs();
    for k in 0..1000u32 {
        clock.advance(Duration::from_millis(2));
        let s = match k {
            10 | 950 => &start,
            700 => &a,
            900 => &select,
            930 => &reset,
            _ => &plain,
        };
        robot.send_state(s);
        let policy = (k % 10 == 0).then_some(&targets[..]);
        let m = ctl.step(None, policy).unwrap();
        modes[m as usize] += 1;
    }
    let n = allocs() - before;
    assert_eq!(n, 0, "{n} allocations in 1000 ticks");
    assert!(
        modes.iter().all(|&c| c > 0),
        "every mode visited: {modes:?}"
    );
    assert_eq!(ctl.fsm.mode(), Mode::MoveToDefault);
    // The counter does see allocations on this thread.
    let before = allocs();
    let v = std::hint::black_box(Vec::<u8>::with_capacity(8));
    assert_eq!(allocs() - before, 1);
    drop(v);
}
