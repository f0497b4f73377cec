//! The real-time control clock (not in lockstep): a thread that sleeps to absolute
//! deadlines on `CLOCK_MONOTONIC` (`clock_nanosleep` with `TIMER_ABSTIME`, so a late
//! wake-up does not push the later deadlines back), with `SCHED_FIFO` and `mlockall`
//! when the process is permitted them, and a polite warning when it is not.
//!
//! A deadline woken a whole period late or more skips the deadlines that passed in the
//! meantime (counted as missed) instead of catching up in a burst: a control step on a
//! stale schedule is worth nothing, and a burst would delay the next one too.
//!
//! The calls are `libc`'s because std has none of them; each `unsafe` block is one
//! system call on values owned here.
#![allow(unsafe_code)]

use std::io;
use std::time::Duration;

use serde::Deserialize;

/// `[realtime]`: how the control thread runs when not in lockstep.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RealtimeSection {
    /// `SCHED_FIFO` priority of the control thread (1..=99); 0 leaves it `SCHED_OTHER`.
    #[serde(default = "default_priority")]
    pub priority: u8,
    /// Lock the process's memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`): no page fault
    /// in the control step.
    #[serde(default = "yes")]
    pub lock_memory: bool,
}

impl Default for RealtimeSection {
    fn default() -> Self {
        RealtimeSection {
            priority: default_priority(),
            lock_memory: true,
        }
    }
}

fn default_priority() -> u8 {
    50
}
fn yes() -> bool {
    true
}

/// One deadline as the [`Ticker`] met it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// Wake-up minus the deadline slept for.
    pub lateness: Duration,
    /// Later deadlines that had passed too at the wake-up: skipped, not caught up.
    pub missed: u64,
}

/// Absolute deadlines one period apart on `CLOCK_MONOTONIC`.
#[derive(Debug, Clone)]
pub struct Ticker {
    period_ns: u64,
    next_ns: u64,
}

/// `CLOCK_MONOTONIC` (ns).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec owned here; CLOCK_MONOTONIC always exists.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

impl Ticker {
    /// Deadlines every `period`, the first one a period from now.
    pub fn new(period: Duration) -> Self {
        let period_ns = (period.as_nanos() as u64).max(1);
        Ticker {
            period_ns,
            next_ns: monotonic_ns() + period_ns,
        }
    }

    /// Sleeps until the next deadline (at once if it passed) and moves on to the first
    /// deadline still ahead.
    pub fn wait(&mut self) -> Tick {
        let deadline = self.next_ns;
        let ts = libc::timespec {
            tv_sec: (deadline / 1_000_000_000) as libc::time_t,
            tv_nsec: (deadline % 1_000_000_000) as libc::c_long,
        };
        loop {
            // SAFETY: `ts` is a valid timespec; no remainder is asked for (absolute).
            let r = unsafe {
                libc::clock_nanosleep(
                    libc::CLOCK_MONOTONIC,
                    libc::TIMER_ABSTIME,
                    &ts,
                    std::ptr::null_mut(),
                )
            };
            if r != libc::EINTR {
                break;
            }
        }
        let late = monotonic_ns().saturating_sub(deadline);
        let missed = late / self.period_ns;
        self.next_ns = deadline + (missed + 1) * self.period_ns;
        Tick {
            lateness: Duration::from_nanos(late),
            missed,
        }
    }

    /// Time left until the next deadline (zero once it passed).
    pub fn remaining(&self) -> Duration {
        Duration::from_nanos(self.next_ns.saturating_sub(monotonic_ns()))
    }

    /// The period.
    pub fn period(&self) -> Duration {
        Duration::from_nanos(self.period_ns)
    }
}

/// What the calling thread got of [`RealtimeSection`]: `Ok` parts, and each refusal
/// with its reason and how to grant it.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Entered {
    /// Running `SCHED_FIFO` at this priority.
    pub fifo: Option<u8>,
    /// The process's memory is locked.
    pub locked: bool,
    /// Refusals, one sentence each.
    pub refused: Vec<String>,
}

impl Entered {
    /// One line for the log when something was refused.
    pub fn warning(&self) -> Option<String> {
        (!self.refused.is_empty()).then(|| {
            format!(
                "real-time: {}; the control loop runs on without them",
                self.refused.join("; ")
            )
        })
    }
}

/// Makes the calling thread the control thread: `SCHED_FIFO` at `s.priority` (the
/// thread only) and the process's memory locked, each when permitted. The timer slack
/// is set to 1 ns either way (`SCHED_OTHER` threads otherwise sleep 50 us past their
/// deadline by default).
pub fn enter(s: &RealtimeSection) -> Entered {
    let mut e = Entered::default();
    // SAFETY: PR_SET_TIMERSLACK takes one integer argument; it affects this thread.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) };
    if s.priority > 0 {
        match set_fifo(s.priority) {
            Ok(()) => e.fifo = Some(s.priority),
            Err(err) => e.refused.push(format!(
                "SCHED_FIFO priority {} refused ({err}): grant CAP_SYS_NICE or an \
                 RLIMIT_RTPRIO of at least {0} (`ulimit -r {0}`, systemd `LimitRTPRIO={0}`)",
                s.priority
            )),
        }
    }
    if s.lock_memory {
        match lock_memory() {
            Ok(()) => e.locked = true,
            Err(why) => e.refused.push(format!(
                "memory not locked ({why}): grant CAP_IPC_LOCK or an unlimited \
                 RLIMIT_MEMLOCK (`ulimit -l unlimited`, systemd `LimitMEMLOCK=infinity`)"
            )),
        }
    }
    e
}

/// `SCHED_FIFO` at `priority` for the calling thread.
pub fn set_fifo(priority: u8) -> io::Result<()> {
    let p = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: `p` is a valid sched_param; pthread_self() is the calling thread.
    let r = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &p) };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::from_raw_os_error(r))
    }
}

/// `mlockall(MCL_CURRENT | MCL_FUTURE)`, only when the memory-lock limit cannot bite
/// later: with a finite RLIMIT_MEMLOCK and no CAP_IPC_LOCK, `MCL_FUTURE` would make
/// the first allocation past the limit fail, so the lock is refused up front.
fn lock_memory() -> Result<(), String> {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `lim` is a valid rlimit owned here.
    unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut lim) };
    if lim.rlim_cur != libc::RLIM_INFINITY && !has_cap_ipc_lock() {
        return Err(format!(
            "RLIMIT_MEMLOCK is {} KiB and CAP_IPC_LOCK is not held",
            lim.rlim_cur / 1024
        ));
    }
    // SAFETY: flags only; affects this process's mappings.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error().to_string())
    }
}

/// Whether CAP_IPC_LOCK (capability 14) is in the effective set (/proc/self/status).
fn has_cap_ipc_lock() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let hex = s.lines().find_map(|l| l.strip_prefix("CapEff:"))?.trim();
            u64::from_str_radix(hex, 16).ok()
        })
        .is_some_and(|caps| caps & (1 << 14) != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_wake_up_skips_the_passed_deadlines() {
        let mut t = Ticker::new(Duration::from_millis(2));
        std::thread::sleep(Duration::from_millis(7));
        let tick = t.wait();
        assert!(tick.missed >= 2, "{tick:?}");
        assert!(tick.lateness >= Duration::from_millis(5), "{tick:?}");
        // The next deadline is ahead again.
        assert!(t.remaining() <= t.period());
    }

    #[test]
    fn refusals_say_how_to_grant() {
        let e = Entered {
            refused: vec!["x refused".into()],
            ..Default::default()
        };
        assert!(e.warning().unwrap().contains("x refused"));
        assert_eq!(Entered::default().warning(), None);
    }
}
