//! The real-time setup of a lab PC: CPU pinning, SCHED_FIFO and mlockall. Each reports clearly
//! when the operating system refuses (unprivileged user, container limits) instead of failing
//! silently; the caller decides whether to go on.

/// Pins the calling thread to CPU `cpu`.
pub fn pin_to_cpu(cpu: usize) -> Result<(), String> {
    // SAFETY: cpu_set_t is plain data; the libc calls get valid pointers to it.
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        libc::CPU_ZERO(&mut set);
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(format!("--cpu {cpu}: no such CPU"));
        }
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(format!(
                "--cpu {cpu}: sched_setaffinity refused: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

/// Runs the calling thread under SCHED_FIFO at `priority` (1 to 99).
pub fn set_fifo(priority: i32) -> Result<(), String> {
    if !(1..=99).contains(&priority) {
        return Err(format!("--fifo {priority}: the priority must be 1 to 99"));
    }
    // SAFETY: sched_param is plain data passed by pointer.
    unsafe {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        if libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) != 0 {
            return Err(format!(
                "--fifo {priority}: SCHED_FIFO refused: {} (needs root or CAP_SYS_NICE / an rtprio limit)",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

/// Runs the calling thread under the ordinary scheduler (SCHED_OTHER, nice as inherited), whatever
/// it inherited: for a helper of the real-time thread (telemetry's), which a thread made after
/// `--fifo` would otherwise share SCHED_FIFO with, at the same priority. Its CPU stays as
/// inherited: with `--cpu` it shares the pinned CPU, and runs there only while the loop waits.
pub fn ordinary_scheduling() -> Result<(), String> {
    // SAFETY: sched_param is plain data passed by pointer.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        if libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) != 0 {
            return Err(format!(
                "leaving SCHED_FIFO refused: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

/// Locks all current and future pages in memory.
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: no pointers.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(format!(
            "--mlock: mlockall refused: {} (needs CAP_IPC_LOCK or a memlock limit)",
            std::io::Error::last_os_error()
        ));
    }
    Ok(())
}
