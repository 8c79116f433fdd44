//! numpy <-> fixed-width rows, with shape errors that name the argument.

use crate::errors::invalid;
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// An array-like argument of floats, any dtype numpy can cast.
pub(crate) type FloatArray<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// A `(K,)` array (one row, `batched = false`) or an `(N, K)` array (N rows).
pub(crate) struct Rows<const K: usize> {
    pub(crate) rows: Vec<[f64; K]>,
    pub(crate) batched: bool,
}

impl<const K: usize> Rows<K> {
    /// Row `i`, or the single row of an unbatched argument (broadcast).
    pub(crate) fn get(&self, i: usize) -> [f64; K] {
        let index = if self.batched { i } else { 0 };
        self.rows.get(index).copied().unwrap_or([0.0; K])
    }

    pub(crate) fn len(&self) -> usize {
        self.rows.len()
    }
}

/// Reads `(K,)` or `(N, K)`.
pub(crate) fn rows<const K: usize>(name: &str, array: &FloatArray<'_>) -> PyResult<Rows<K>> {
    let view = array.as_array();
    let batched = match view.shape() {
        [k] if *k == K => false,
        [_, k] if *k == K => true,
        shape => {
            return Err(invalid(format!(
                "{name} must have shape ({K},) or (N, {K}); got {shape:?}"
            )))
        }
    };
    let n = if batched { view.len() / K } else { 1 };
    let mut rows: Vec<[f64; K]> = if (n * K * 8) as u64 >= crate::memory::UNCHECKED_BYTES {
        crate::memory::py_vec_with_capacity(&format!("reading {n} rows of {name}"), n)?
    } else {
        Vec::with_capacity(n)
    };
    match view.as_slice() {
        // C-contiguous: one pass over memory.
        Some(flat) => rows.extend(flat.chunks_exact(K).map(|c| {
            let mut row = [0.0; K];
            row.copy_from_slice(c);
            row
        })),
        // Any other layout (a transpose, a broadcast): through a 2-D view, without copying
        // (iterating an IxDyn view element by element is an order of magnitude slower).
        None => {
            let fill = |values: &mut dyn Iterator<Item = f64>| {
                let mut row = [0.0; K];
                for (slot, v) in row.iter_mut().zip(values) {
                    *slot = v;
                }
                row
            };
            if batched {
                let two = view
                    .into_dimensionality::<numpy::ndarray::Ix2>()
                    .map_err(|e| invalid(format!("{name}: cannot read the array ({e})")))?;
                rows.extend(two.rows().into_iter().map(|r| fill(&mut r.iter().copied())));
            } else {
                rows.push(fill(&mut view.iter().copied()));
            }
        }
    }
    Ok(Rows { rows, batched })
}

/// Reads exactly `(N, K)` with N = `expected` (if given).
pub(crate) fn table<const K: usize>(
    name: &str,
    array: &FloatArray<'_>,
    expected: Option<usize>,
) -> PyResult<Vec<[f64; K]>> {
    let wanted = expected.map_or_else(|| "N".to_string(), |n| n.to_string());
    if !matches!(array.shape(), [_, k] if *k == K) {
        return Err(invalid(format!(
            "{name} must have shape ({wanted}, {K}); got {:?}",
            array.shape()
        )));
    }
    let r = rows::<K>(name, array)?;
    match expected {
        Some(n) if n != r.len() => Err(invalid(format!(
            "{name} has {} rows but {n} are required",
            r.len()
        ))),
        _ => Ok(r.rows),
    }
}

/// Reads `(K,)` exactly.
pub(crate) fn vector<const K: usize>(name: &str, array: &FloatArray<'_>) -> PyResult<[f64; K]> {
    if array.shape() != [K] {
        return Err(invalid(format!(
            "{name} must have shape ({K},); got {:?}",
            array.shape()
        )));
    }
    // Contiguous (as nearly always): copied straight, without the rows' vector.
    if let Some(row) = array.as_slice().ok().and_then(|s| <[f64; K]>::try_from(s).ok()) {
        return Ok(row);
    }
    let r = rows::<K>(name, array)?;
    match (r.batched, r.rows.first()) {
        (false, Some(row)) => Ok(*row),
        _ => Err(invalid(format!(
            "{name} must have shape ({K},); got {:?}",
            array.as_array().shape()
        ))),
    }
}

/// Reads a `(K,)` argument of a call made at every step (`Simulator.step`, `Episode.step`):
/// a contiguous float64 array is read in place, anything else as [`vector`] reads it. Taking
/// the argument as a `FloatArray` registers and releases a borrow with numpy's borrow tracker,
/// which cost as much as the rest of the call's conversions (callgrind, `benches/README.md`).
pub(crate) fn step_vector<const K: usize>(arg: &str, obj: &Bound<'_, PyAny>) -> PyResult<[f64; K]> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        // A copy made with the GIL held, which numpy's own readers rely on too.
        if let Some(row) = a.to_vec().ok().and_then(|v| <[f64; K]>::try_from(v).ok()) {
            return Ok(row);
        }
    }
    // The argument's conversion errors as pyo3 reports them for a `FloatArray` parameter: the
    // error itself, with the note "while processing 'arg'".
    let array: FloatArray<'_> = obj.extract().inspect_err(|e: &PyErr| {
        let _ = e
            .value(obj.py())
            .call_method1("add_note", (format!("while processing '{arg}'"),));
    })?;
    vector::<K>(arg, &array)
}

/// The batch size of the leading argument and a check that a companion argument matches it
/// (or is a single row, broadcast).
pub(crate) fn check_broadcast<const K: usize>(
    name: &str,
    r: &Rows<K>,
    lead: &str,
    n: usize,
    lead_batched: bool,
) -> PyResult<()> {
    if r.batched && (!lead_batched || r.len() != n) {
        let lead_shape = if lead_batched {
            format!("{n} rows")
        } else {
            "one row".to_string()
        };
        return Err(invalid(format!(
            "{name} has {} rows but {lead} has {lead_shape}; pass one row to broadcast",
            r.len()
        )));
    }
    Ok(())
}

/// The most floats an array made here copies instead of taking over its vector.
const SMALL_ARRAY: usize = 512;

/// A float array of shape `shape` from row-major values.
pub(crate) fn array<'py>(py: Python<'py>, values: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    // A small array is copied into numpy's own memory: handing numpy the vector costs a
    // second Python object (the vector's owner), more than copying a few hundred floats.
    let flat = if values.len() <= SMALL_ARRAY {
        PyArray1::from_slice(py, &values)
    } else {
        PyArray1::from_vec(py, values)
    };
    // A 1-D array is its own shape: a reshape would make a second array object (a fifth of an
    // environment step's instructions).
    if let [n] = shape {
        if *n == flat.len() {
            return Ok(flat.into_any());
        }
    }
    Ok(flat.reshape(shape)?.into_any())
}
