//! The two clocks of a plant or executive loop:
//!
//! - [`Clock::Lockstep`]: the plant steps as soon as the command for its
//!   last state has arrived: deterministic, as fast as the CPU allows;
//! - [`Clock::RealTime`]: a 1 kHz loop on absolute deadlines
//!   (`clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`, so lateness does
//!   not accumulate), with `SCHED_FIFO` and `mlockall` when the process is
//!   permitted. The measured period and the overruns are reported
//!   ([`PeriodStats`]), not assumed.

use std::time::Duration;

/// How a loop is paced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    /// Step when the peer has answered.
    Lockstep,
    /// Step every `period` of wall time.
    RealTime {
        /// The loop period (1 ms at 1 kHz).
        period: Duration,
    },
}

/// What real-time privileges were obtained.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RealTimePrivileges {
    /// `SCHED_FIFO` was set on the calling thread.
    pub fifo: bool,
    /// All pages are locked in memory.
    pub mlockall: bool,
}

/// Asks for `SCHED_FIFO` at `priority` (1-99) and `mlockall`; each is
/// skipped silently when not permitted (the result says which held).
pub fn request_real_time(priority: i32) -> RealTimePrivileges {
    let mut got = RealTimePrivileges::default();
    // SAFETY: plain syscalls on the calling thread/process with valid
    // arguments; failure is reported by the return value only.
    unsafe {
        let param = libc::sched_param {
            sched_priority: priority.clamp(1, 99),
        };
        got.fifo = libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) == 0;
        got.mlockall = libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0;
    }
    got
}

fn now_ns() -> i128 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec to write into.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    i128::from(ts.tv_sec) * 1_000_000_000 + i128::from(ts.tv_nsec)
}

fn sleep_until_ns(t: i128) {
    let ts = libc::timespec {
        tv_sec: (t / 1_000_000_000) as libc::time_t,
        tv_nsec: (t % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: `ts` is a valid absolute time; a null remainder is allowed
    // with TIMER_ABSTIME. EINTR returns early; the caller re-checks.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            core::ptr::null_mut(),
        );
    }
}

/// A periodic timer on absolute deadlines of the monotonic clock.
#[derive(Debug)]
pub struct Periodic {
    period_ns: i128,
    next_ns: i128,
    last_wake_ns: Option<i128>,
    stats: PeriodStats,
}

impl Periodic {
    /// A timer whose first deadline is one `period` from now.
    pub fn new(period: Duration) -> Self {
        let period_ns = i128::try_from(period.as_nanos())
            .unwrap_or(1_000_000)
            .max(1);
        Self {
            period_ns,
            next_ns: now_ns() + period_ns,
            last_wake_ns: None,
            stats: PeriodStats::default(),
        }
    }

    /// Time left to the next deadline (zero when it has passed).
    pub fn remaining(&self) -> Duration {
        let left = self.next_ns - now_ns();
        Duration::from_nanos(u64::try_from(left.max(0)).unwrap_or(0))
    }

    /// Sleeps until the next deadline and advances it by one period. A loop
    /// that overran its deadline does not sleep; when it is late by more
    /// than a period, the missed deadlines are skipped (and counted) rather
    /// than run back to back.
    pub fn wait(&mut self) {
        let now = now_ns();
        if now < self.next_ns {
            sleep_until_ns(self.next_ns);
        } else {
            self.stats.overruns += 1;
        }
        let woke = now_ns();
        if let Some(last) = self.last_wake_ns {
            self.stats
                .record((woke - last) as f64 * 1e-9, self.period_ns as f64 * 1e-9);
        }
        self.last_wake_ns = Some(woke);
        self.next_ns += self.period_ns;
        if woke > self.next_ns {
            let missed = (woke - self.next_ns) / self.period_ns + 1;
            self.stats.skipped += missed as u64;
            self.next_ns += missed * self.period_ns;
        }
    }

    /// The measured periods so far.
    pub fn stats(&self) -> &PeriodStats {
        &self.stats
    }
}

/// Measured periods of a real-time loop (s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PeriodStats {
    /// Periods measured.
    pub count: u64,
    /// Shortest period (s).
    pub min_s: f64,
    /// Longest period (s).
    pub max_s: f64,
    /// Sum of periods (s), for the mean.
    pub sum_s: f64,
    /// Sum of squared deviations from the nominal period (s^2).
    pub sum_sq_jitter_s2: f64,
    /// Largest |period - nominal| (s).
    pub max_jitter_s: f64,
    /// Deadlines reached already late (no sleep).
    pub overruns: u64,
    /// Deadlines skipped because the loop was more than a period late.
    pub skipped: u64,
}

impl PeriodStats {
    fn record(&mut self, period_s: f64, nominal_s: f64) {
        if self.count == 0 {
            self.min_s = period_s;
            self.max_s = period_s;
        }
        self.count += 1;
        self.min_s = self.min_s.min(period_s);
        self.max_s = self.max_s.max(period_s);
        self.sum_s += period_s;
        let jitter = period_s - nominal_s;
        self.sum_sq_jitter_s2 += jitter * jitter;
        self.max_jitter_s = self.max_jitter_s.max(jitter.abs());
    }

    /// Mean period (s).
    pub fn mean_s(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum_s / self.count as f64
        }
    }

    /// RMS deviation from the nominal period (s).
    pub fn rms_jitter_s(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.sum_sq_jitter_s2 / self.count as f64).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_periodic_timer_keeps_its_mean_period() {
        let mut t = Periodic::new(Duration::from_millis(1));
        let start = std::time::Instant::now();
        for _ in 0..50 {
            t.wait();
        }
        let s = t.stats();
        assert_eq!(s.count, 49);
        // Absolute deadlines: 50 periods take at least 50 ms, however noisy
        // the machine (a relative sleep would drift further).
        assert!(start.elapsed() >= Duration::from_millis(49));
        assert!(s.min_s > 0.0 && s.max_s >= s.min_s);
    }

    #[test]
    fn a_late_loop_skips_deadlines_instead_of_bursting() {
        let mut t = Periodic::new(Duration::from_millis(1));
        t.wait();
        std::thread::sleep(Duration::from_millis(5));
        t.wait();
        assert!(t.stats().overruns >= 1);
        assert!(t.stats().skipped >= 3);
        // The next deadline is in the future again.
        assert!(t.remaining() > Duration::ZERO);
    }
}
