//! The memory budget of a worker process: a hard data limit from the
//! kernel, and an allocator that turns a refused allocation into a known
//! exit status.
//!
//! `setrlimit(RLIMIT_DATA)` bounds the private writable memory of the
//! process (heap, anonymous maps, thread stacks), whoever allocates it:
//! our code, faer, nalgebra or OpenBLAS. A Rust allocation past it returns
//! null, and [`BudgetAllocator`] then ends the worker with
//! [`OUT_OF_BUDGET`] instead of the abort Rust would print, so that the
//! server can tell a request that needs too much memory from a crash.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, Ordering};

/// Exit status of a worker that ran out of its memory budget.
pub const OUT_OF_BUDGET: i32 = 86;

static IN_WORKER: AtomicBool = AtomicBool::new(false);

/// The system allocator, except that in a worker a refused allocation ends
/// the process with [`OUT_OF_BUDGET`]. Install it in the binary:
/// `#[global_allocator] static A: BudgetAllocator = BudgetAllocator;`.
pub struct BudgetAllocator;

#[cold]
fn refused() {
    if IN_WORKER.load(Ordering::Relaxed) {
        // SAFETY: _exit only ends the process; nothing is unwound or freed.
        unsafe { libc::_exit(OUT_OF_BUDGET) }
    }
}

fn checked(p: *mut u8) -> *mut u8 {
    if p.is_null() {
        refused();
    }
    p
}

// SAFETY: every call is forwarded to `System` unchanged; only a null
// result is looked at.
unsafe impl GlobalAlloc for BudgetAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        checked(unsafe { System.alloc(layout) })
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        checked(unsafe { System.alloc_zeroed(layout) })
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        checked(unsafe { System.realloc(ptr, layout, new_size) })
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Limits this process's data segment to what it uses now plus `bytes`,
/// and makes a refused allocation end it with [`OUT_OF_BUDGET`].
pub fn enter(bytes: u64) -> std::io::Result<()> {
    let total = data_bytes().saturating_add(bytes);
    let limit = libc::rlimit {
        rlim_cur: total as libc::rlim_t,
        rlim_max: total as libc::rlim_t,
    };
    // SAFETY: setrlimit reads the struct it is given.
    if unsafe { libc::setrlimit(libc::RLIMIT_DATA, &limit) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    IN_WORKER.store(true, Ordering::Relaxed);
    keep_freed_memory();
    Ok(())
}

/// Blocks up to this size come from malloc's heap and are reused once
/// freed; larger ones are mapped and unmapped each time.
const MMAP_THRESHOLD: libc::c_int = 64 << 20;

/// Free memory at the top of the heap kept for the next request, up to
/// this much.
const TRIM_THRESHOLD: libc::c_int = 128 << 20;

/// Fixes glibc's mmap and trim thresholds. Left dynamic, they move with
/// the largest block freed so far: after one large answer, a 100-DOF
/// response's 8 MB matrices were mapped, faulted in page by page and
/// unmapped on every request (70 ms a call became 110 ms). The kept
/// memory still counts against the budget (`RLIMIT_DATA` covers the heap).
fn keep_freed_memory() {
    // SAFETY: mallopt only sets malloc's parameters.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
    }
}

/// The data segment of this process in bytes (`VmData`; 0 when unknown).
fn data_bytes() -> u64 {
    let Ok(status) = std::fs::read_to_string("/proc/self/status") else {
        return 0;
    };
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmData:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// Resident memory of this process in bytes (0 when /proc is unreadable).
pub fn resident_bytes() -> u64 {
    let Ok(statm) = std::fs::read_to_string("/proc/self/statm") else {
        return 0;
    };
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .unwrap_or(0);
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    pages * page.max(0) as u64
}

/// Resident memory kept after a request: freed heap memory up to this is
/// left for the next request to reuse.
const KEEP_RESIDENT_BYTES: u64 = 256 << 20;

/// The resident memory after a large request, in bytes: as it is while
/// within [`KEEP_RESIDENT_BYTES`], so that a next request right behind it
/// reuses the freed heap rather than fault fresh pages in (the worker
/// hands it back once idle, [`trim_when_idle`]); else measured again after
/// the freed memory is handed back ([`trim`]). Trimming every time made
/// each large request fault its whole working set in again
/// (docs/BENCHMARKS.md, "Measurements behind the code").
pub fn settle() -> u64 {
    let resident = resident_bytes();
    if resident <= KEEP_RESIDENT_BYTES {
        return resident;
    }
    trim();
    resident_bytes()
}

/// Hands freed heap memory back ([`trim`]) once standard input (the
/// server's requests) has had nothing to read for `idle`; returns at once
/// when a request comes first.
pub fn trim_when_idle(idle: std::time::Duration) {
    let mut fd = libc::pollfd {
        fd: libc::STDIN_FILENO,
        events: libc::POLLIN,
        revents: 0,
    };
    let ms = libc::c_int::try_from(idle.as_millis()).unwrap_or(libc::c_int::MAX);
    // SAFETY: poll reads and writes the one pollfd it is given.
    if unsafe { libc::poll(&mut fd, 1, ms) } == 0 {
        trim();
    }
}

/// Hands freed heap memory back to the system (glibc's `malloc_trim`).
fn trim() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only walks the allocator's own free lists.
    unsafe {
        libc::malloc_trim(0);
    }
}

#[cfg(test)]
mod tests {
    /// After the warm-up, an eigenproblem of a modal analysis grows the
    /// data segment by its own needs only, not by a matrix product's
    /// packing buffer (960 MiB where the L3 is reported as 480 MiB).
    #[test]
    fn the_warm_up_takes_the_product_scratch_ahead() {
        crate::solver::linalg::scratch::reserve();
        let before = super::data_bytes();
        let a = nalgebra::DMatrix::from_fn(40, 40, |i, j| match i.abs_diff(j) {
            0 => 2.0,
            1 => -1.0,
            _ => 0.0,
        });
        let (values, _) = crate::solver::linalg::faer_sym_eigen(&a).unwrap();
        assert_eq!(values.len(), 40);
        let grown = super::data_bytes().saturating_sub(before);
        assert!(grown < 64 << 20, "the data segment grew by {grown} bytes");
    }
}
