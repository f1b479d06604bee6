//! The one OS call of isolation that the standard library does not offer safely.
#![allow(unsafe_code)]

/// Linux: asks the kernel to kill this process when the thread that spawned it ends, so a
/// worker stuck in an FMU call does not outlive a master killed with SIGKILL. Elsewhere,
/// the end of standard input is the only signal (the worker exits when it reads it).
pub(super) fn die_with_parent() {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: prctl(PR_SET_PDEATHSIG, sig) takes two integers, touches no memory of
        // ours and only changes this process's own death signal.
        unsafe {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong);
        }
    }
}
