//! The injected clock of the control loop.
//!
//! The FSM takes `now: Duration` (time since an arbitrary fixed epoch, monotonic) on every tick;
//! [`crate::Controller`] reads it from a [`Clock`]. Real deployments use [`MonotonicClock`],
//! tests use [`ManualClock`] and drive time explicitly. [`Pacer`] keeps a fixed rate on any
//! [`Clock`] (the control loop of [`crate::run_deploy`] and the sim bridge's physics loop).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A monotonic time source.
pub trait Clock {
    /// Time since the clock's epoch.
    fn now(&self) -> Duration;
}

/// `std::time::Instant` since construction.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock {
    start: Instant,
}

impl MonotonicClock {
    pub fn new() -> Self {
        Self {
            start: Instant::now(),
        }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        self.start.elapsed()
    }
}

/// A clock that only moves when told to. Clones share the same time, so a test keeps one handle
/// and gives another to the controller.
#[derive(Debug, Clone, Default)]
pub struct ManualClock {
    nanos: Arc<AtomicU64>,
}

impl ManualClock {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn set(&self, t: Duration) {
        self.nanos.store(t.as_nanos() as u64, Ordering::Relaxed);
    }
    pub fn advance(&self, dt: Duration) {
        self.nanos
            .fetch_add(dt.as_nanos() as u64, Ordering::Relaxed);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::Relaxed))
    }
}

/// Fixed-rate scheduling against a [`Clock`]: tick `k` is due at `t0 + k·period`, with `t0` the
/// time of the first call. A tick that is late by more than `max_lag` restarts the schedule at
/// that tick (counted in [`Pacer::overruns`]) instead of bursting to catch up.
#[derive(Debug, Clone)]
pub struct Pacer {
    period: Duration,
    max_lag: Duration,
    next: Option<Duration>,
    overruns: u64,
}

impl Pacer {
    /// A pacer with `period` > 0 and `max_lag` = 5 periods.
    pub fn new(period: Duration) -> Self {
        Self {
            period,
            max_lag: period * 5,
            next: None,
            overruns: 0,
        }
    }
    /// Tick period.
    pub fn period(&self) -> Duration {
        self.period
    }
    /// How long to wait at time `now` before running the next tick (zero when it is due or late);
    /// advances the schedule by one tick.
    pub fn next_wait(&mut self, now: Duration) -> Duration {
        let due = *self.next.get_or_insert(now);
        let wait = due.saturating_sub(now);
        if now > due + self.max_lag {
            self.overruns += 1;
            self.next = Some(now + self.period);
        } else {
            self.next = Some(due + self.period);
        }
        wait
    }
    /// Sleeps (`std::thread::sleep`) until the next tick is due on `clock`.
    pub fn wait<C: Clock>(&mut self, clock: &C) {
        let w = self.next_wait(clock.now());
        if !w.is_zero() {
            std::thread::sleep(w);
        }
    }
    /// Forgets the schedule: the next tick is due at once, and a planned pause before it (one
    /// the caller spent on purpose, e.g. waiting for acknowledgements) is not an overrun.
    pub fn restart(&mut self) {
        self.next = None;
    }
    /// Times the schedule was restarted because a tick was later than `max_lag`.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn pacer_waits_for_the_schedule_and_restarts_after_a_long_stall() {
        let mut p = Pacer::new(10 * MS);
        assert_eq!(p.next_wait(100 * MS), Duration::ZERO); // first tick: now
        assert_eq!(p.next_wait(103 * MS), 7 * MS); // due at 110
        assert_eq!(p.next_wait(125 * MS), Duration::ZERO); // due at 120, 5 ms late: no restart
        assert_eq!(p.next_wait(126 * MS), 4 * MS); // due at 130
        assert_eq!(p.overruns(), 0);
        assert_eq!(p.next_wait(200 * MS), Duration::ZERO); // due at 140, 60 ms late > 50: restart
        assert_eq!(p.overruns(), 1);
        assert_eq!(p.next_wait(201 * MS), 9 * MS); // due at 210
    }
}
