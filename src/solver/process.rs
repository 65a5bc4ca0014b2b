//! Process-wide settings of the linear-algebra libraries under Ipopt, made once before the
//! first solve.
//!
//! # SCOTCH single-threaded
//!
//! MUMPS's nested-dissection ordering SCOTCH (`mumps_pivot_order 3`, pedalopt's default) is
//! the threaded SCOTCH 7 in Debian. Its threads make the ordering, and with it every
//! iterate, differ from run to run; with one thread repeated solves are bit-identical
//! (`tests/reproducible.rs`). SCOTCH takes its thread count from the environment variable
//! `SCOTCH_PTHREAD_NUMBER`, so [`prepare`] sets it to `1` before Ipopt is first created.
//! The binary calls [`prepare`] at the top of `main`, while it is still single-threaded;
//! [`crate::solver::solve`] calls it again (a no-op after the first call) for library users.
//! Setting the variable is process-wide: it is the documented price of reproducibility, and a
//! value the user exported beforehand is replaced (and reported by [`scotch_threads_before`]).
//!
//! SCOTCH also draws pseudo-random numbers from one generator per process, whose state
//! carries over from one ordering to the next: the second solve in a process would order
//! differently from the first (measured: ACT10, N = 20, 85 vs 87 iterations). [`before_solve`]
//! resets the generator (`SCOTCH_randomReset`, looked up in the already loaded SCOTCH library)
//! before every solve, so each solve is the same as the first one of a fresh process.
//!
//! # Heap without mmap churn
//!
//! MUMPS allocates its factorisation workspace (tens of MB at N = 100) afresh for every
//! factorisation. glibc serves blocks above its mmap threshold by `mmap` and returns them by
//! `munmap`, so each factorisation faults in and zeroes fresh pages (system time). [`prepare`]
//! serves every block from the heap (no mmap) and stops heap trimming (`mallopt`), so freed
//! workspace is reused. Measured (ACT10, N = 50, 2026-12-15, `/usr/bin/time`): system time
//! 1.00 s → 0.04 s, wall 9.39 → 8.79 s, identical iterates.

use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

static PREPARE: Once = Once::new();
static HAD_OTHER_SCOTCH_THREADS: AtomicBool = AtomicBool::new(false);

/// The environment variable SCOTCH 7 reads for its thread count.
pub const SCOTCH_THREADS_VARIABLE: &str = "SCOTCH_PTHREAD_NUMBER";

/// Make the process-wide settings above (idempotent).
pub fn prepare() {
    PREPARE.call_once(|| {
        let before = std::env::var(SCOTCH_THREADS_VARIABLE).ok();
        if before.as_deref() != Some("1") {
            HAD_OTHER_SCOTCH_THREADS.store(before.is_some(), Ordering::Relaxed);
            // SAFETY: `set_var` is unsound only when another thread reads or writes the
            // environment at the same time. The binary calls `prepare` first thing in `main`
            // (one thread); library callers reach it inside the solver's global lock before
            // Ipopt or MUMPS exist, and Rust's own environment accesses are serialised by
            // std. See the module docs.
            unsafe { std::env::set_var(SCOTCH_THREADS_VARIABLE, "1") };
        }
        tune_allocator();
    });
}

/// Per-solve reset (call inside the solver lock, before Ipopt is created): SCOTCH's random
/// generator back to its initial state. Returns whether SCOTCH was found in the process.
pub fn before_solve() -> bool {
    prepare();
    reset_scotch_random()
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn reset_scotch_random() -> bool {
    use std::os::raw::{c_char, c_void};
    unsafe extern "C" {
        fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    }
    // RTLD_DEFAULT (a null handle in glibc): search the libraries already loaded, i.e.
    // the SCOTCH that MUMPS links.
    // SAFETY: a NUL-terminated name; dlsym only looks the symbol up.
    let f = unsafe { dlsym(std::ptr::null_mut(), c"SCOTCH_randomReset".as_ptr()) };
    if f.is_null() {
        return false;
    }
    // SAFETY: SCOTCH_randomReset is `void SCOTCH_randomReset(void)` (scotch.h).
    let reset: unsafe extern "C" fn() = unsafe { std::mem::transmute(f) };
    unsafe { reset() };
    true
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn reset_scotch_random() -> bool {
    false
}

/// Whether the user had exported `SCOTCH_PTHREAD_NUMBER` with another value (replaced by 1).
pub fn scotch_threads_before() -> bool {
    HAD_OTHER_SCOTCH_THREADS.load(Ordering::Relaxed)
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_allocator() {
    use std::os::raw::c_int;
    unsafe extern "C" {
        fn mallopt(param: c_int, value: c_int) -> c_int;
    }
    // glibc's malloc.h: M_TRIM_THRESHOLD -1, M_MMAP_MAX -4. No block is served by mmap
    // (the mmap threshold alone cannot exceed 32 MiB, and MUMPS's workspace at N = 100 is
    // larger), and freed heap memory is kept for the next factorisation.
    const M_TRIM_THRESHOLD: c_int = -1;
    const M_MMAP_MAX: c_int = -4;
    // SAFETY: plain glibc calls with valid parameters; they only change allocator tuning.
    unsafe {
        mallopt(M_MMAP_MAX, 0);
        mallopt(M_TRIM_THRESHOLD, c_int::MAX);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_allocator() {}
