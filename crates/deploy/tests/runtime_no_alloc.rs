//! The policy runtime's tick (observation assembly, normalization, the full-size actor
//! [512, 256, 256], target mapping; for a student also its world model: object adapter,
//! projection, privilege adapter) allocates nothing: 1000 ticks under a counting allocator.

mod counting_alloc;
mod fixture;

use haic_core::robot::{DEFAULT_JOINT_POS, NUM_JOINTS};
use haic_deploy::{PolicyRuntime, RobotState};

use counting_alloc::allocs;

#[test]
fn thousand_runtime_ticks_allocate_nothing() {
    for a in [
        fixture::artifact(&[512, 256, 256]),
        fixture::student_artifact(&[512, 256, 256]),
    ] {
        ticks_allocate_nothing(&a);
    }
}

fn ticks_allocate_nothing(a: &haic_deploy::PolicyArtifact) {
    let a = a.clone();
    let mut rt = PolicyRuntime::new(&a).unwrap();
    let mut s = RobotState {
        q: DEFAULT_JOINT_POS,
        ..Default::default()
    };
    let mut ls = haic_deploy::LowState::default();
    let mut out = [0f32; NUM_JOINTS];
    let mut sum = 0.0;
    let before = allocs();
    for k in 0..1000usize {
        s.q[k % NUM_JOINTS] += 0.001;
        s.gyro[k % 3] = 0.01 * k as f64;
        if k == 500 {
            rt.reset(7);
        }
        if k % 3 == 0 {
            rt.tick_low_state(&ls, &mut out);
            ls.motor_state[k % NUM_JOINTS].q += 0.01;
        } else if k % 3 == 1 {
            sum += rt.tick_next(&s)[0];
        } else {
            sum += rt.tick(&s, k % fixture::FRAMES)[3];
        }
    }
    let n = allocs() - before;
    assert_eq!(n, 0, "{n} allocations in 1000 ticks");
    assert!(sum.is_finite());
    let before = allocs();
    let v = std::hint::black_box(Vec::<u8>::with_capacity(8));
    assert_eq!(allocs() - before, 1);
    drop(v);
}
