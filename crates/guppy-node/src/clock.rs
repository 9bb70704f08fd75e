//! The control thread's clock and real-time set-up: `CLOCK_MONOTONIC` in nanoseconds,
//! absolute-deadline sleeps (`clock_nanosleep` with `TIMER_ABSTIME`, so a late wake-up never
//! shifts later deadlines), and `--realtime` (SCHED_FIFO, mlockall, CPU affinity).

/// Nanoseconds of `CLOCK_MONOTONIC` (the clock `std::time::Instant` uses on Linux).
pub fn mono_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until `CLOCK_MONOTONIC` reads `deadline_ns` (returns at once if it has passed).
/// Interrupted sleeps resume toward the same deadline.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is valid; the remaining-time pointer may be null with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// Sleeps until `deadline_ns - spin_ns`, then busy-waits to the deadline (spin_ns = 0: no
/// spin). Spinning trades CPU for a smaller wake-up lateness.
pub fn wait_until_ns(deadline_ns: u64, spin_ns: u64) {
    if spin_ns == 0 {
        sleep_until_ns(deadline_ns);
        return;
    }
    sleep_until_ns(deadline_ns.saturating_sub(spin_ns));
    while mono_ns() < deadline_ns {
        std::hint::spin_loop();
    }
}

/// Sets the calling thread's timer slack to 1 ns (Linux lets an ordinary thread's timers fire
/// up to 50 us late by default, to batch wake-ups; real-time threads have no slack). Returns
/// whether it was accepted.
pub fn minimise_timer_slack() -> bool {
    // SAFETY: PR_SET_TIMERSLACK takes one integer argument and affects only this thread.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) == 0 }
}

/// What `--realtime` asked for and what it got.
#[derive(Clone, Debug, Default)]
pub struct RealtimeReport {
    /// SCHED_FIFO at the given priority: `Ok` or why not.
    pub fifo: Option<Result<i32, String>>,
    /// mlockall(MCL_CURRENT | MCL_FUTURE).
    pub mlockall: Option<Result<(), String>>,
    /// Pinned to this CPU.
    pub affinity: Option<Result<usize, String>>,
}

impl RealtimeReport {
    /// Whether everything asked for was granted.
    pub fn all_granted(&self) -> bool {
        self.fifo.as_ref().is_none_or(Result::is_ok)
            && self.mlockall.as_ref().is_none_or(Result::is_ok)
            && self.affinity.as_ref().is_none_or(Result::is_ok)
    }

    /// One line per item, for the log: `SCHED_FIFO 80: granted` or the reason.
    pub fn lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        if let Some(fifo) = &self.fifo {
            lines.push(match fifo {
                Ok(priority) => format!("SCHED_FIFO priority {priority}: granted"),
                Err(e) => format!(
                    "SCHED_FIFO: NOT granted ({e}); the control thread runs with ordinary \
                     scheduling"
                ),
            });
        }
        if let Some(lock) = &self.mlockall {
            lines.push(match lock {
                Ok(()) => "mlockall: granted".to_owned(),
                Err(e) => format!("mlockall: NOT granted ({e}); memory may be paged out"),
            });
        }
        if let Some(affinity) = &self.affinity {
            lines.push(match affinity {
                Ok(cpu) => format!("CPU affinity: pinned to CPU {cpu}"),
                Err(e) => format!("CPU affinity: NOT set ({e}); the thread may migrate"),
            });
        }
        lines
    }
}

fn last_os_error(what: &str) -> String {
    let error = std::io::Error::last_os_error();
    let hint = match error.raw_os_error() {
        Some(libc::EPERM) => " - needs root or the capability (CAP_IPC_LOCK, CAP_SYS_NICE)",
        Some(libc::ENOMEM) => " - the locked-memory limit (ulimit -l) is too small",
        _ => "",
    };
    format!("{what}: {error}{hint}")
}

/// Number of CPUs this process may run on.
pub fn cpu_count() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// Makes the calling thread real-time: SCHED_FIFO at `priority` (1..=99), all memory locked,
/// and pinned to `cpu` (default: the last CPU). Each part that is not permitted is reported,
/// not fatal.
pub fn make_current_thread_realtime(priority: i32, cpu: Option<usize>) -> RealtimeReport {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: a plain call on the calling thread with a valid parameter block. It returns the
    // error number rather than setting errno.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    let fifo = if rc == 0 {
        Ok(priority)
    } else {
        let error = std::io::Error::from_raw_os_error(rc);
        let hint = if rc == libc::EPERM {
            " - needs root, CAP_SYS_NICE or an rtprio limit (ulimit -r)"
        } else {
            ""
        };
        Err(format!("{error}{hint}"))
    };
    // SAFETY: mlockall has no pointer arguments.
    let mlockall = if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok(())
    } else {
        Err(last_os_error("mlockall"))
    };
    let cpu = cpu.unwrap_or(cpu_count().saturating_sub(1));
    // SAFETY: `set` is a zeroed cpu_set_t, filled by CPU_SET, passed with its size.
    let affinity = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
            Ok(cpu)
        } else {
            Err(last_os_error("sched_setaffinity"))
        }
    };
    RealtimeReport {
        fifo: Some(fifo),
        mlockall: Some(mlockall),
        affinity: Some(affinity),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_and_sleep_reaches_deadline() {
        let start = mono_ns();
        let deadline = start + 2_000_000;
        wait_until_ns(deadline, 0);
        assert!(mono_ns() >= deadline);
        let deadline = mono_ns() + 1_000_000;
        wait_until_ns(deadline, 200_000);
        assert!(mono_ns() >= deadline);
        // A past deadline returns at once (no assertion on how fast: tests never time).
        sleep_until_ns(start);
    }
}
