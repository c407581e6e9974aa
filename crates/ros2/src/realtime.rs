//! Real-time scheduling for the node and the simulated robot, as ros2_control's controller
//! manager sets itself up on a real arm: the memory locked (`mlockall`, so that no page fault
//! stalls a cycle) and the thread under `SCHED_FIFO` at a stated priority, before the DDS
//! participant starts, so that RustDDS's threads — which receive the joint states — inherit it.
//!
//! Without it the loop runs under Linux's normal time sharing and any busy process on the same
//! core delays it (the figures of `bench/ros2/run.sh`, with and without). A priority needs
//! root, `CAP_SYS_NICE`, or an `rtprio` limit (ROS 2's advice: a `realtime` group with
//! `rtprio 99` and `memlock unlimited` in `/etc/security/limits.conf`); a kernel with
//! `PREEMPT_RT` bounds the remaining latency.

use crate::Error;

/// What [`apply`] asks of the operating system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Realtime {
    /// The `SCHED_FIFO` priority, 1–99 (ros2_control's controller manager uses 50).
    pub priority: i32,
    /// Lock the process's memory, current and future (`mlockall`).
    pub lock_memory: bool,
}

/// The priorities `SCHED_FIFO` has on Linux.
pub const PRIORITIES: std::ops::RangeInclusive<i32> = 1..=99;

/// Puts the calling thread under `SCHED_FIFO` at `rt.priority` (threads it starts afterwards
/// inherit it) and, when asked, locks the process's memory.
///
/// # Errors
/// A priority outside 1–99, or the system refusing (no permission, a memlock limit), with
/// what to change.
pub fn apply(rt: &Realtime) -> Result<(), Error> {
    if !PRIORITIES.contains(&rt.priority) {
        return Err(Error::Realtime(format!(
            "priority {}: SCHED_FIFO has {}–{}",
            rt.priority,
            PRIORITIES.start(),
            PRIORITIES.end()
        )));
    }
    imp::apply(rt)
}

/// The calling thread's scheduling policy and priority: `Some(priority)` under `SCHED_FIFO`,
/// `None` under any other policy.
pub fn current_fifo_priority() -> Option<i32> {
    imp::current_fifo_priority()
}

#[cfg(target_os = "linux")]
mod imp {
    use super::Realtime;
    use crate::Error;

    pub(super) fn apply(rt: &Realtime) -> Result<(), Error> {
        if rt.lock_memory {
            // SAFETY: mlockall takes flags only and touches no memory of ours.
            if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
                let e = std::io::Error::last_os_error();
                return Err(Error::Realtime(format!(
                    "locking the memory (mlockall): {e}; needs root, CAP_IPC_LOCK or a memlock \
                     limit to match (`ulimit -l`, /etc/security/limits.conf)"
                )));
            }
        }
        let param = libc::sched_param { sched_priority: rt.priority };
        // SAFETY: `param` is a valid sched_param for the call's duration; the thread is ours.
        let r =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if r != 0 {
            let e = std::io::Error::from_raw_os_error(r);
            return Err(Error::Realtime(format!(
                "SCHED_FIFO at priority {}: {e}; needs root, CAP_SYS_NICE or an rtprio limit of \
                 at least {} (`ulimit -r`, /etc/security/limits.conf)",
                rt.priority, rt.priority
            )));
        }
        Ok(())
    }

    pub(super) fn current_fifo_priority() -> Option<i32> {
        let mut policy = 0;
        let mut param = libc::sched_param { sched_priority: 0 };
        // SAFETY: both out-pointers are valid for the call; the thread is ours.
        let r =
            unsafe { libc::pthread_getschedparam(libc::pthread_self(), &mut policy, &mut param) };
        (r == 0 && policy == libc::SCHED_FIFO).then_some(param.sched_priority)
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    use super::Realtime;
    use crate::Error;

    pub(super) fn apply(_: &Realtime) -> Result<(), Error> {
        Err(Error::Realtime("SCHED_FIFO and mlockall are set up on Linux only".into()))
    }

    pub(super) fn current_fifo_priority() -> Option<i32> {
        None
    }
}
