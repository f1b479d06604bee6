//! The operating system's part of the master: crash handling around FMI calls, and free
//! disk space. With [`crate::fmi2`] the only module with `unsafe` code.
//!
//! # An FMU's crash never passes silently
//!
//! Every FMI call made through [`crate::fmi2::Instance`] is bracketed by [`in_call`]: a few
//! relaxed atomic stores into a per-thread record (the instance name, the C function, the
//! communication point), cleared when the call returns. [`install_crash_handler`] (opt-in:
//! a front end calls it once) adds handlers for SIGSEGV, SIGBUS, SIGFPE, SIGILL and SIGABRT
//! and an `atexit` guard. When one of them finds an FMI call in progress on its thread:
//!
//! 1. it writes one line to stderr naming the instance, the call, the time and the signal
//!    (or `exit()`), built in a fixed buffer with `write(2)` only (async-signal-safe: no
//!    allocation, no lock);
//! 2. it wakes a helper thread (blocked in `read(2)` on a pipe; started when the first CSV
//!    writer or temporary folder registers, so a process with nothing to write out or
//!    remove has none) with one `write(2)` and waits for its answer on a second pipe
//!    (`poll(2)`), up to [`HELPER_WAIT`]. The helper runs in a
//!    normal context: it asks every CSV writer fed by the crashed thread to write out all
//!    its complete rows ([`crate::results::CsvWriter`]'s drain, done by the writer's own
//!    thread, which was not interrupted), prints how many rows up to which time each file
//!    holds, and removes the temporary extraction folders registered with
//!    [`register_temporary`];
//! 3. it ends the process with `_exit(4)`.
//!
//! A fault with no FMI call in progress on its thread is not ours to explain: the previous
//! handler is put back and the signal takes its course (Rust's stack-overflow report, or the
//! default action). An `exit()` with no FMI call in progress (the normal end of `main`) is
//! left alone. A crash on a thread of the FMU's own is therefore not reported as an FMU
//! crash.

use std::ffi::c_int;
use std::path::PathBuf;
use std::ptr;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, Weak};
use std::time::Duration;

/// The alternate signal stack of the thread that installs the handler.
const ALT_STACK: usize = 256 * 1024;

/// How long a crashing thread waits for the helper to write out the results.
pub const HELPER_WAIT: Duration = Duration::from_secs(20);

/// The FMI call in progress on one thread.
struct CallRecord {
    name: AtomicPtr<u8>,
    name_len: AtomicUsize,
    /// NULL when no call is in progress.
    function: AtomicPtr<&'static str>,
    time: AtomicU64,
}

impl CallRecord {
    const fn new() -> Self {
        CallRecord {
            name: AtomicPtr::new(ptr::null_mut()),
            name_len: AtomicUsize::new(0),
            function: AtomicPtr::new(ptr::null_mut()),
            time: AtomicU64::new(0),
        }
    }
}

thread_local! {
    // const-initialised and without Drop: a plain TLS slot, readable from a signal handler
    // running on the same thread.
    static CURRENT: CallRecord = const { CallRecord::new() };
    // The sweep run this thread is making (u64::MAX: none), for the crash report.
    static RUN: AtomicU64 = const { AtomicU64::new(u64::MAX) };
}

/// Names the run the calling thread makes from now on (a sweep's run id), so that a crash
/// report says `(run N)`; `None`: no run.
pub fn set_run(id: Option<u64>) {
    RUN.with(|r| r.store(id.unwrap_or(u64::MAX), Ordering::Relaxed));
}

/// Runs `call` (one FFI call into an FMU) with this thread's call record naming
/// `instance`, `function` and `time` (NaN: no communication point yet).
#[inline(always)]
pub(crate) fn in_call<R>(
    instance: &str,
    function: &'static &'static str,
    time: f64,
    call: impl FnOnce() -> R,
) -> R {
    CURRENT.with(|r| {
        r.name
            .store(instance.as_ptr().cast_mut(), Ordering::Relaxed);
        r.name_len.store(instance.len(), Ordering::Relaxed);
        r.time.store(time.to_bits(), Ordering::Relaxed);
        r.function
            .store(ptr::from_ref(function).cast_mut(), Ordering::Relaxed);
    });
    // Signal handlers run on this thread: keep the compiler from sinking the stores.
    std::sync::atomic::compiler_fence(Ordering::SeqCst);
    let result = call();
    std::sync::atomic::compiler_fence(Ordering::SeqCst);
    CURRENT.with(|r| r.function.store(ptr::null_mut(), Ordering::Relaxed));
    result
}

/// A number that identifies the calling thread while it lives.
#[inline]
pub(crate) fn thread_tag() -> usize {
    CURRENT.with(|r| ptr::from_ref(r) as usize)
}

/// What [`CrashDrain::owner`] returns for a drain to run whichever thread crashed.
pub(crate) const ANY_THREAD: usize = 0;

/// Something that can write out its results when the thread feeding it has crashed (the
/// CSV writer; a sweep's table, fed by several workers). Called on the helper thread.
pub(crate) trait CrashDrain: Send + Sync {
    /// The [`thread_tag`] of the thread that fed it last, or [`ANY_THREAD`].
    fn owner(&self) -> usize;
    /// Writes out every complete row; returns the line to print (without the program name).
    fn drain(&self, wait: Duration) -> Option<String>;
}

static DRAINS: Mutex<Vec<Weak<dyn CrashDrain>>> = Mutex::new(Vec::new());
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Registers a CSV writer's drain (kept weakly: a dropped writer is skipped).
pub(crate) fn register_drain(drain: Weak<dyn CrashDrain>) {
    {
        let mut d = DRAINS.lock().unwrap_or_else(|p| p.into_inner());
        d.retain(|w| w.strong_count() > 0);
        d.push(drain);
    }
    start_helper();
}

/// Registers a temporary folder to remove if the process ends in an FMU crash.
pub(crate) fn register_temporary(path: PathBuf) {
    TEMPORARIES
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .push(path);
    start_helper();
}

/// Starts the helper thread, once, if the crash handler is installed (a registration
/// before the install has it started by the install).
fn start_helper() {
    if !INSTALLED.load(Ordering::SeqCst) {
        return;
    }
    let started = HELPER.get_or_init(|| {
        let mut wake = [-1 as c_int; 2];
        let mut done = [-1 as c_int; 2];
        // SAFETY: each array has room for the two descriptors pipe2 writes.
        if unsafe { libc::pipe2(wake.as_mut_ptr(), libc::O_CLOEXEC) } != 0
            // SAFETY: as above.
            || unsafe { libc::pipe2(done.as_mut_ptr(), libc::O_CLOEXEC) } != 0
        {
            return Err(format!("pipe2: {}", std::io::Error::last_os_error()));
        }
        let (wake_read, done_write) = (wake[0], done[1]);
        std::thread::Builder::new()
            .name("cosim-crash".to_owned())
            .spawn(move || helper(wake_read, done_write))
            .map_err(|e| format!("cannot start the crash helper thread: {e}"))?;
        HELPER_DONE_FD.store(done[0], Ordering::SeqCst);
        HELPER_WRITE_FD.store(wake[1], Ordering::SeqCst);
        Ok(())
    });
    if let Err(e) = started {
        let program = PROGRAM.get().map_or("", String::as_str);
        // Once: the crash line is still printed, but the rows are not written out.
        static TOLD: AtomicBool = AtomicBool::new(false);
        if !TOLD.swap(true, Ordering::SeqCst) {
            eprintln!("{program}: warning: {e}: after an FMU crash the CSV may miss its last rows");
        }
    }
}

/// Forgets a temporary folder (it was removed normally).
pub(crate) fn unregister_temporary(path: &std::path::Path) {
    TEMPORARIES
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .retain(|p| p != path);
}

static INSTALLED: AtomicBool = AtomicBool::new(false);
static CRASHING: AtomicBool = AtomicBool::new(false);
static CRASH_THREAD: AtomicUsize = AtomicUsize::new(0);
static HELPER_WRITE_FD: AtomicI32 = AtomicI32::new(-1);
/// The read end of the pipe on which the helper says it is done.
static HELPER_DONE_FD: AtomicI32 = AtomicI32::new(-1);
static HELPER: OnceLock<Result<(), String>> = OnceLock::new();
/// The alternate signal stack of the installing thread ([`install_crash_handler`]). Never
/// read: it keeps the buffer reachable for a leak checker (`#[used]`, or the optimiser drops
/// the store to a write-only static and valgrind reports the stack definitely lost).
#[used]
static ALT_STACK_BASE: AtomicPtr<u8> = AtomicPtr::new(ptr::null_mut());
/// The program name and the run label, for the messages (set once by the install).
static PROGRAM: OnceLock<String> = OnceLock::new();

const SIGNALS: [c_int; 5] = [
    libc::SIGSEGV,
    libc::SIGBUS,
    libc::SIGFPE,
    libc::SIGILL,
    libc::SIGABRT,
];

/// The handlers that were there before ours, in the order of [`SIGNALS`].
struct Previous([libc::sigaction; 5]);
// SAFETY: plain data (handler addresses, masks, flags), only read after it is set.
unsafe impl Sync for Previous {}
// SAFETY: as above.
unsafe impl Send for Previous {}
static PREVIOUS: OnceLock<Previous> = OnceLock::new();

/// Installs the crash handlers and the at-exit guard (see the module documentation);
/// `program` starts every message (`program: error: ...`). Idempotent; returns an error
/// text if the helper thread, the pipe or a handler cannot be set up.
pub fn install_crash_handler(program: &str) -> Result<(), String> {
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return Ok(());
    }
    let _ = PROGRAM.set(program.to_owned());
    let registered = !DRAINS.lock().unwrap_or_else(|p| p.into_inner()).is_empty()
        || !TEMPORARIES
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .is_empty();
    if registered {
        start_helper();
        if let Some(Err(e)) = HELPER.get() {
            return Err(e.clone());
        }
    }

    // The installing thread (the one that will run the FMUs, as a rule) gets an alternate
    // signal stack large enough for the handler even after a stack overflow in an FMU;
    // other threads use the one Rust's runtime gives every thread.
    let stack: &'static mut [u8] = Box::leak(vec![0u8; ALT_STACK].into_boxed_slice());
    // Kept for the whole process (the kernel holds the only other pointer to it): a leak
    // checker sees it reachable, not lost.
    ALT_STACK_BASE.store(stack.as_mut_ptr(), Ordering::Relaxed);
    let alt = libc::stack_t {
        ss_sp: stack.as_mut_ptr().cast(),
        ss_flags: 0,
        ss_size: stack.len(),
    };
    // SAFETY: `alt` describes a leaked buffer that lives for the whole process.
    unsafe { libc::sigaltstack(&alt, ptr::null_mut()) };
    // SAFETY: an all-zero sigaction is a valid value (SIG_DFL, empty mask, no flags).
    let mut previous: [libc::sigaction; 5] = unsafe { std::mem::zeroed() };
    for (slot, &sig) in previous.iter_mut().zip(&SIGNALS) {
        // SAFETY: a valid out-parameter; reading the current action changes nothing.
        unsafe { libc::sigaction(sig, ptr::null(), slot) };
    }
    let _ = PREVIOUS.set(Previous(previous));
    for &sig in &SIGNALS {
        // SAFETY: zeroed is a valid sigaction; we fill the handler, mask and flags.
        let mut action: libc::sigaction = unsafe { std::mem::zeroed() };
        action.sa_sigaction = on_signal as *const () as usize;
        action.sa_flags = libc::SA_SIGINFO | libc::SA_ONSTACK;
        // SAFETY: `sa_mask` is a valid sigset_t to initialise.
        unsafe { libc::sigemptyset(&mut action.sa_mask) };
        // SAFETY: `action` is fully initialised and `on_signal` has the SA_SIGINFO
        // signature; it only makes async-signal-safe calls (see `crash`).
        if unsafe { libc::sigaction(sig, &action, ptr::null_mut()) } != 0 {
            return Err(format!(
                "sigaction({sig}): {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    // SAFETY: `at_exit` is an `extern "C" fn()` that lives for the whole process.
    if unsafe { libc::atexit(at_exit) } != 0 {
        return Err("atexit failed".to_owned());
    }
    Ok(())
}

/// The signal handler. Async-signal-safe: atomics, `sigaction`, `write`, `nanosleep`,
/// `_exit` only.
extern "C" fn on_signal(sig: c_int, _info: *mut libc::siginfo_t, _context: *mut libc::c_void) {
    let in_call = CURRENT.with(|r| !r.function.load(Ordering::Relaxed).is_null());
    if !in_call
        || CRASHING.load(Ordering::SeqCst) && CRASH_THREAD.load(Ordering::SeqCst) == thread_tag()
    {
        // Not an FMU's crash (or a second fault while we handle one): let the previous
        // handler or the default action have it.
        restore(sig);
        return;
    }
    crash(Some(sig));
}

/// The at-exit guard: only acts when `exit()` is called from inside an FMI call.
extern "C" fn at_exit() {
    let in_call = CURRENT.with(|r| !r.function.load(Ordering::Relaxed).is_null());
    if in_call {
        crash(None);
    }
}

/// Puts the previous action of `sig` back.
fn restore(sig: c_int) {
    if let (Some(previous), Some(i)) = (PREVIOUS.get(), SIGNALS.iter().position(|&s| s == sig)) {
        // SAFETY: the saved action was returned by sigaction; sigaction is
        // async-signal-safe.
        unsafe { libc::sigaction(sig, &previous.0[i], ptr::null_mut()) };
    } else {
        // SAFETY: as above.
        unsafe { libc::signal(sig, libc::SIG_DFL) };
    }
}

/// The crash message's buffer (see `crash`).
struct LineCell(std::cell::UnsafeCell<Line>);
// SAFETY: written by one thread only, the first to crash (guarded by CRASHING).
unsafe impl Sync for LineCell {}
static LINE: LineCell = LineCell(std::cell::UnsafeCell::new(Line {
    bytes: [0; 1024],
    len: 0,
}));

/// A fixed buffer for building a message without allocating.
struct Line {
    bytes: [u8; 1024],
    len: usize,
}

impl Line {
    fn push(&mut self, s: &[u8]) {
        let n = s.len().min(self.bytes.len() - self.len);
        self.bytes[self.len..self.len + n].copy_from_slice(&s[..n]);
        self.len += n;
    }

    fn push_int(&mut self, mut x: u64) {
        let mut digits = [0u8; 20];
        let mut i = digits.len();
        loop {
            i -= 1;
            digits[i] = b'0' + (x % 10) as u8;
            x /= 10;
            if x == 0 {
                break;
            }
        }
        self.push(&digits[i..]);
    }
}

fn signal_name(sig: c_int) -> &'static [u8] {
    match sig {
        libc::SIGSEGV => b"SIGSEGV (segmentation fault)",
        libc::SIGBUS => b"SIGBUS (bus error)",
        libc::SIGFPE => b"SIGFPE (arithmetic exception)",
        libc::SIGILL => b"SIGILL (illegal instruction)",
        libc::SIGABRT => b"SIGABRT (abort)",
        _ => b"a fatal signal",
    }
}

fn write_all(fd: c_int, mut bytes: &[u8]) {
    while !bytes.is_empty() {
        // SAFETY: `bytes` is valid for its length; write(2) is async-signal-safe.
        let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
        if n <= 0 {
            if n < 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
                continue;
            }
            return;
        }
        bytes = &bytes[n as usize..];
    }
}

fn sleep_briefly() {
    let ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 1_000_000,
    };
    // SAFETY: a valid timespec; nanosleep is async-signal-safe.
    unsafe { libc::nanosleep(&ts, ptr::null_mut()) };
}

/// The crash path, on the crashed thread (in a signal handler or the at-exit guard).
fn crash(sig: Option<c_int>) -> ! {
    if CRASHING.swap(true, Ordering::SeqCst) {
        // Another thread is reporting a crash and will end the process.
        loop {
            sleep_briefly();
        }
    }
    CRASH_THREAD.store(thread_tag(), Ordering::SeqCst);
    // SAFETY: only the one thread that won the CRASHING swap above gets here, once: the
    // buffer is not aliased. It is static so that the handler needs little stack (the
    // alternate signal stack of a thread is small).
    let line = unsafe { &mut *LINE.0.get() };
    if let Some(p) = PROGRAM.get() {
        line.push(p.as_bytes());
        line.push(b": ");
    }
    line.push(b"error: instance `");
    CURRENT.with(|r| {
        let name = r.name.load(Ordering::Relaxed);
        let len = r.name_len.load(Ordering::Relaxed);
        if !name.is_null() {
            // SAFETY: the record points at the instance's name, alive for the whole call
            // that is still in progress on this thread.
            line.push(unsafe { std::slice::from_raw_parts(name, len) });
        }
        line.push(b"` ");
        match sig {
            Some(s) => {
                line.push(b"crashed with ");
                line.push(signal_name(s));
                line.push(b" in ");
            }
            None => line.push(b"called exit() in "),
        }
        let function = r.function.load(Ordering::Relaxed);
        if !function.is_null() {
            // SAFETY: a non-null function pointer is a `&'static &'static str`.
            line.push(unsafe { *function }.as_bytes());
        }
        let t = f64::from_bits(r.time.load(Ordering::Relaxed));
        if !t.is_nan() {
            line.push(b" at t = ");
            let mut b = zmij::Buffer::new();
            line.push(b.format(t).as_bytes());
        }
    });
    let run = RUN.with(|r| r.load(Ordering::Relaxed));
    if run != u64::MAX {
        line.push(b" (run ");
        line.push_int(run);
        line.push(b")");
    }
    line.push(b"\n");
    write_all(2, &line.bytes[..line.len]);

    let fd = HELPER_WRITE_FD.load(Ordering::SeqCst);
    let done = HELPER_DONE_FD.load(Ordering::SeqCst);
    if fd >= 0 && done >= 0 {
        write_all(fd, b"!");
        let mut waiting = libc::pollfd {
            fd: done,
            events: libc::POLLIN,
            revents: 0,
        };
        let timeout = HELPER_WAIT.as_millis() as c_int;
        // SAFETY: one valid pollfd; poll(2) is async-signal-safe. It returns when the
        // helper writes its byte (or closes the pipe), or at the timeout.
        while unsafe { libc::poll(&mut waiting, 1, timeout) } < 0
            && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted
        {}
    }
    // SAFETY: _exit is async-signal-safe and ends the process at once.
    unsafe { libc::_exit(4) }
}

/// The helper thread: waits for a crash, then writes out the results (normal context) and
/// says so on `done_fd`.
fn helper(read_fd: c_int, done_fd: c_int) {
    let mut byte = [0u8; 1];
    loop {
        // SAFETY: a valid one-byte buffer and our own pipe's read end.
        let n = unsafe { libc::read(read_fd, byte.as_mut_ptr().cast(), 1) };
        if n == 1 {
            break;
        }
        if n < 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
            continue;
        }
        return;
    }
    let crashed = CRASH_THREAD.load(Ordering::SeqCst);
    let program = PROGRAM.get().map_or("", String::as_str);
    let drains: Vec<Arc<dyn CrashDrain>> = DRAINS
        .try_lock()
        .map(|d| d.iter().filter_map(Weak::upgrade).collect())
        .unwrap_or_default();
    for d in drains
        .iter()
        .filter(|d| d.owner() == crashed || d.owner() == ANY_THREAD)
    {
        if let Some(text) = d.drain(HELPER_WAIT / 2) {
            write_all(2, format!("{program}: {text}\n").as_bytes());
        }
    }
    if let Ok(t) = TEMPORARIES.try_lock() {
        for path in t.iter() {
            let _ = std::fs::remove_dir_all(path);
        }
    }
    write_all(done_fd, b"!");
}

/// Whether the process `pid` is alive (Linux: `/proc/<pid>` exists); `None` when that
/// cannot be told on this system.
pub(crate) fn process_alive(pid: u32) -> Option<bool> {
    if !std::path::Path::new("/proc/self").exists() {
        return None;
    }
    Some(std::path::Path::new("/proc").join(pid.to_string()).exists())
}

/// The CPU the calling thread is running on, where the system tells (Linux).
pub(crate) fn current_cpu() -> Option<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: no arguments; returns -1 on failure.
        let cpu = unsafe { libc::sched_getcpu() };
        usize::try_from(cpu).ok()
    }
    #[cfg(not(target_os = "linux"))]
    None
}

/// This thread's CPU set, and that set without `cpu` when `cpu` is in it and others are.
#[cfg(target_os = "linux")]
fn cpus_without(cpu: usize) -> Option<(libc::cpu_set_t, libc::cpu_set_t)> {
    let size = std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: an all-zero cpu_set_t is the empty set.
    let mut allowed: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `allowed` is a valid out-parameter of `size` bytes; 0 is this thread.
    if unsafe { libc::sched_getaffinity(0, size, &mut allowed) } != 0
        || cpu >= libc::CPU_SETSIZE as usize
    {
        return None;
    }
    // SAFETY: `cpu` is below CPU_SETSIZE; `allowed` is a valid set.
    if !unsafe { libc::CPU_ISSET(cpu, &allowed) && libc::CPU_COUNT(&allowed) >= 2 } {
        return None;
    }
    let mut elsewhere = allowed;
    // SAFETY: `cpu` is below CPU_SETSIZE; `elsewhere` is a valid set.
    unsafe { libc::CPU_CLR(cpu, &mut elsewhere) };
    Some((allowed, elsewhere))
}

/// Moves the calling thread to another CPU than `cpu` when it may run on one, and leaves
/// it free to run anywhere it could before: the first call returns once the thread runs
/// elsewhere, the second only widens its set again ([`spawn_beside`] for why).
pub(crate) fn move_off_cpu(cpu: usize) {
    #[cfg(target_os = "linux")]
    if let Some((allowed, elsewhere)) = cpus_without(cpu) {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // SAFETY: valid sets of `size` bytes for this thread.
        unsafe {
            if libc::sched_setaffinity(0, size, &elsewhere) == 0 {
                libc::sched_setaffinity(0, size, &allowed);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = cpu;
}

/// Spawns `f` on a new thread made by `builder`, started on another CPU than the caller's
/// when it may run on one, and free to run anywhere the caller may once started (nothing
/// stays pinned). The scheduler of some hosts (a 2-CPU virtual machine, measured in
/// docs/benchmarks.md) places a new thread, and wakes a sleeping one, on the CPU of the
/// thread that made or woke it unless the sleeper's last CPU is idle: a helper that the
/// master wakes at every chunk (the CSV writer), or one made to work beside it (opening a
/// system's archives), then ran in the master's place instead of beside it.
pub(crate) fn spawn_beside<F, T>(
    builder: std::thread::Builder,
    f: F,
) -> std::io::Result<std::thread::JoinHandle<T>>
where
    F: FnOnce() -> T + Send + 'static,
    T: Send + 'static,
{
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::thread::JoinHandleExt;
        let Some((allowed, elsewhere)) = current_cpu().and_then(cpus_without) else {
            return builder.spawn(f);
        };
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // The new thread widens its set again only once it was narrowed (or not at all).
        let (placed, wait) = std::sync::mpsc::channel::<()>();
        let handle = builder.spawn(move || {
            let _ = wait.recv();
            // SAFETY: a valid set of `size` bytes for this thread.
            unsafe { libc::sched_setaffinity(0, size, &allowed) };
            f()
        })?;
        // SAFETY: the thread is alive until joined (the handle is ours); a valid set of
        // `size` bytes. A runnable thread moves at once to a CPU of the set.
        unsafe { libc::pthread_setaffinity_np(handle.as_pthread_t(), size, &elsewhere) };
        let _ = placed.send(());
        Ok(handle)
    }
    #[cfg(not(target_os = "linux"))]
    builder.spawn(f)
}

/// The bytes available to an unprivileged user on the file system holding `path`
/// (`statvfs`'s `f_bavail × f_frsize`).
pub fn available_space(path: &std::path::Path) -> std::io::Result<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes())
        .map_err(|_| std::io::Error::other("a path with a NUL byte"))?;
    // SAFETY: zeroed is a valid statvfs to be filled in.
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is NUL-terminated and `s` a valid out-parameter.
    if unsafe { libc::statvfs(c.as_ptr(), &mut s) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    #[allow(clippy::unnecessary_cast)]
    Ok((s.f_bavail as u64).saturating_mul(s.f_frsize as u64))
}

/// Linux: asks the kernel to kill this process when the thread that spawned it ends, so an
/// isolation worker stuck in an FMU call does not outlive a master killed with SIGKILL.
/// Elsewhere, the end of standard input is the only signal (the worker exits when it reads
/// it).
pub(crate) fn die_with_parent() {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: prctl(PR_SET_PDEATHSIG, sig) takes two integers, touches no memory of
        // ours and only changes this process's own death signal.
        unsafe {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong);
        }
    }
}
