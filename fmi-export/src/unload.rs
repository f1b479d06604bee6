//! Nothing an FMU allocated survives the unloading of its binary.
//!
//! A model's variable table and description ([`crate::model_vars!`]) are built on the heap
//! at first use and then read, immutable, by every instance of the process: the
//! `&'static ModelInfo` the model's `info()` returns. "Static" in a shared library means "as
//! long as the library is loaded", so they are freed when it is unloaded: a host that
//! `dlopen`s / `dlclose`s the FMU in a loop (fmpy's `FMU2Slave` per run, a parameter study)
//! would otherwise lose them at every unload (issue 12: 43 kB per load of the plant).
//!
//! How, portably and soundly:
//!
//! - The tables live in [`Table`] cells, which register themselves here when they are built.
//! - The first `fmi2Instantiate` of the binary registers [`at_unload`] with the C library's
//!   `atexit`. Called from a shared library, that is a per-library registration on both of
//!   our platforms: glibc's `atexit` (from `libc_nonshared.a`, linked into the library) is
//!   `__cxa_atexit(f, NULL, __dso_handle)`, run by `dlclose` when this library is unmapped,
//!   and mingw-w64's DLL start-up code (`dllcrt2.o`) defines its own `atexit` whose table runs
//!   at `DLL_PROCESS_DETACH` (`FreeLibrary`). At process exit it runs too, like any atexit
//!   function.
//! - [`at_unload`] frees the tables only when no instance is alive and none is being made
//!   (the count [`LiveInstance`] keeps), and closes the count in the same atomic step, so no
//!   later `fmi2Instantiate` can reach a freed table. Every reference to a table is taken
//!   inside an FMI call on a live instance (or in `fmi2Instantiate`, counted from its start),
//!   so none outlives the table. A host that unloads the library with instances still alive
//!   (a leak of its own) keeps the tables: freeing them then could leave a thread inside the
//!   library with a dangling reference at process exit.
//!
//! Only the C API (`fmi2Instantiate`) registers the hook, so a Rust program that links a model
//! crate as a library and reads its `info()` directly never has its tables freed under it.
//!
//! This module is one of the two places of the layer with `unsafe` (with [`crate::ffi`]).

use std::ffi::c_int;
use std::ptr;
use std::sync::atomic::{AtomicPtr, AtomicUsize, Ordering};
use std::sync::{Mutex, Once};

/// Something this module frees at unload.
trait Release: Sync {
    /// Free what the cell holds; later reads rebuild it.
    ///
    /// # Safety
    /// No reference handed out by the cell may be used afterwards.
    unsafe fn release(&self);
}

/// The cells to free at unload. One binary holds one model (a test binary may link a few; a
/// model with structural parameters has a table per size, built when that size is first used);
/// a cell that finds no free slot is simply never freed (as before this module existed).
static REGISTRY: Mutex<[Option<&'static dyn Release>; 32]> = Mutex::new([None; 32]);

/// A value built at first use and freed when the binary is unloaded (see the module doc).
pub struct Table<T: Send + Sync + 'static> {
    ptr: AtomicPtr<T>,
}

impl<T: Send + Sync + 'static> Table<T> {
    #[allow(clippy::new_without_default)]
    pub const fn new() -> Self {
        Table {
            ptr: AtomicPtr::new(ptr::null_mut()),
        }
    }

    /// The value, built by `build` if this is the first use.
    #[inline]
    pub fn get_or_init(&'static self, build: impl FnOnce() -> T) -> &'static T {
        let p = self.ptr.load(Ordering::Acquire);
        if p.is_null() {
            return self.init(build);
        }
        // SAFETY: a non-null pointer came from Box::into_raw in `init` and is freed only by
        // `release`, which runs when no reference can be in use any more (module doc).
        unsafe { &*p }
    }

    #[cold]
    fn init(&'static self, build: impl FnOnce() -> T) -> &'static T {
        // Built outside the lock, so a `build` that reads another table cannot deadlock; a
        // racing thread's value is dropped.
        let built = Box::into_raw(Box::new(build()));
        let mut registry = REGISTRY.lock().unwrap_or_else(|p| p.into_inner());
        let value = match self.ptr.compare_exchange(
            ptr::null_mut(),
            built,
            Ordering::AcqRel,
            Ordering::Acquire,
        ) {
            Ok(_) => built,
            Err(existing) => {
                // SAFETY: `built` came from Box::into_raw above and was never shared.
                drop(unsafe { Box::from_raw(built) });
                existing
            }
        };
        let me: &'static dyn Release = self;
        let known = registry
            .iter()
            .flatten()
            .any(|r| ptr::addr_eq(*r as *const dyn Release, me as *const dyn Release));
        if !known && let Some(slot) = registry.iter_mut().find(|s| s.is_none()) {
            *slot = Some(me);
        }
        // SAFETY: as in `get_or_init`: non-null, from Box::into_raw, not yet released.
        unsafe { &*value }
    }
}

impl<T: Send + Sync + 'static> Release for Table<T> {
    unsafe fn release(&self) {
        let p = self.ptr.swap(ptr::null_mut(), Ordering::AcqRel);
        if !p.is_null() {
            // SAFETY: from Box::into_raw in `init`; the swap makes this the only release,
            // and by the caller's contract no reference to it is used any more.
            drop(unsafe { Box::from_raw(p) });
        }
    }
}

/// Instances alive plus `fmi2Instantiate` calls in progress; [`CLOSED`] once freed.
static LIVE: AtomicUsize = AtomicUsize::new(0);
const CLOSED: usize = 1 << (usize::BITS - 1);
static HOOK: Once = Once::new();

unsafe extern "C" {
    /// The C library's `atexit` (per library when called from one: module doc).
    fn atexit(f: extern "C" fn()) -> c_int;
}

/// Counts one instance (or one `fmi2Instantiate` in progress) while it lives.
pub(crate) struct LiveInstance(());

impl LiveInstance {
    /// `None` once the tables were freed (the library is being unloaded).
    pub(crate) fn new() -> Option<LiveInstance> {
        HOOK.call_once(|| {
            // SAFETY: `at_unload` is a plain `extern "C" fn()` of this library, which the C
            // library calls at most once, when this library is unloaded or the process exits.
            unsafe { atexit(at_unload) };
        });
        if LIVE.fetch_add(1, Ordering::AcqRel) & CLOSED != 0 {
            LIVE.fetch_sub(1, Ordering::AcqRel);
            return None;
        }
        Some(LiveInstance(()))
    }
}

impl Drop for LiveInstance {
    fn drop(&mut self) {
        LIVE.fetch_sub(1, Ordering::AcqRel);
    }
}

/// Free every registered table when no instance is alive (module doc).
extern "C" fn at_unload() {
    if LIVE
        .compare_exchange(0, CLOSED, Ordering::AcqRel, Ordering::Acquire)
        .is_err()
    {
        return;
    }
    let mut registry = REGISTRY.lock().unwrap_or_else(|p| p.into_inner());
    for slot in registry.iter_mut() {
        if let Some(table) = slot.take() {
            // SAFETY: no instance is alive and none can be made any more (CLOSED), and only
            // FMI calls on instances (or fmi2Instantiate, counted) read the tables.
            unsafe { table.release() };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_built_once_and_rebuilt_after_release() {
        static T: Table<Vec<u32>> = Table::new();
        let mut builds = 0;
        let a = T.get_or_init(|| {
            builds += 1;
            vec![1, 2, 3]
        });
        assert_eq!(a, &[1, 2, 3]);
        let b = T.get_or_init(|| {
            builds += 1;
            vec![9]
        });
        assert!(std::ptr::eq(a, b));
        assert_eq!(builds, 1);
        // SAFETY: neither `a` nor `b` is used after this.
        unsafe { T.release() };
        assert_eq!(T.get_or_init(|| vec![4]), &[4]);
        let registry = REGISTRY.lock().unwrap();
        let me: &dyn Release = &T;
        let entries = registry
            .iter()
            .flatten()
            .filter(|r| ptr::addr_eq(**r as *const dyn Release, me as *const dyn Release))
            .count();
        assert_eq!(entries, 1, "registered once");
    }
}
