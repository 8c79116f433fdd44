//! Allocations sized by the caller's input, refused with `MemoryError` before they are made.
//!
//! A request larger than the memory the system has available (Linux's `MemAvailable`), or one
//! the allocator refuses, raises `MemoryError` with its size: the interpreter is never aborted
//! and no page is touched first.

use pyo3::exceptions::PyMemoryError;
use pyo3::PyErr;

/// Bytes of memory available now (Linux's `MemAvailable`), or None where the system does not
/// say. For the Python layer, which checks its own large arrays the same way.
#[pyo3::pyfunction]
pub(crate) fn available_memory() -> Option<u64> {
    available()
}

/// Bytes of memory available now, if the system says.
pub(crate) fn available() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}

/// Requests below this are not checked against `MemAvailable` (reading /proc/meminfo costs
/// microseconds, more than a small array's whole conversion); `try_reserve` still reports a
/// failed allocation.
pub(crate) const UNCHECKED_BYTES: u64 = 64 << 20;

/// A message if `bytes` cannot be had, naming `what` and the size.
pub(crate) fn check(what: &str, bytes: u64) -> Result<(), String> {
    if bytes < UNCHECKED_BYTES {
        return Ok(());
    }
    match available() {
        Some(free) if bytes > free => Err(format!(
            "{what} needs {:.3} GB but {:.3} GB of memory are available",
            bytes as f64 / 1e9,
            free as f64 / 1e9
        )),
        _ => Ok(()),
    }
}

/// An empty vector with room for `n` elements, or a message naming `what` and the size.
pub(crate) fn vec_with_capacity<T>(what: &str, n: usize) -> Result<Vec<T>, String> {
    let bytes = (n as u64).saturating_mul(std::mem::size_of::<T>() as u64);
    check(what, bytes)?;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        format!(
            "{what} needs {:.3} GB, which could not be allocated",
            bytes as f64 / 1e9
        )
    })?;
    Ok(v)
}

/// [`vec_with_capacity`] with the message as `MemoryError`.
pub(crate) fn py_vec_with_capacity<T>(what: &str, n: usize) -> Result<Vec<T>, PyErr> {
    vec_with_capacity(what, n).map_err(PyMemoryError::new_err)
}
