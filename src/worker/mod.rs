//! Computations in supervised worker processes.
//!
//! The server never computes itself: each POST is handed, with its body, to
//! one of `workers` child processes (this binary started as `worker`),
//! which runs the same handlers and sends the answer back. The isolation is
//! hard rather than cooperative: a worker past its deadline is killed
//! (SIGKILL), whatever code it is in (LAPACK, nalgebra, faer), and
//! one that needs more memory than its budget is stopped by the kernel's
//! data limit; either way the server answers a problem and starts a fresh
//! worker, and the next request is served as usual.
//!
//! - [`protocol`]: the frames on the pipes.
//! - [`pool`]: the server's side: leases, deadlines, replacement.
//! - [`child`]: the worker's side: its loop and its limits.
//! - [`budget`]: the memory limit and the allocator that reports it.

pub mod budget;
pub mod child;
pub mod pool;
pub mod protocol;

pub use pool::WorkerPool;
