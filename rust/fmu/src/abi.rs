//! What the FMI 2.0 and 3.0 layers share: the status codes (the same numbers in both), pointer
//! checks, and the loops over value references that turn an [`Instance`]'s results into
//! statuses and log lines.

use crate::instance::Instance;
use crate::variables::Type;
use std::ffi::{c_char, c_int, c_void, CStr};

/// fmi2OK, fmi3OK.
pub const OK: c_int = 0;
/// fmi2Discard, fmi3Discard.
pub const DISCARD: c_int = 2;
/// fmi2Error, fmi3Error.
pub const ERROR: c_int = 3;
/// fmi2Fatal, fmi3Fatal.
pub const FATAL: c_int = 4;

/// An FMI instance: the model instance and how to log.
pub trait Component {
    /// The model instance.
    fn instance(&mut self) -> &mut Instance;
    /// Logs `message` with `status` through the importer's callback.
    fn log(&self, status: c_int, message: &str);

    /// The status of `r`, its error logged.
    fn status(&self, r: Result<(), String>) -> c_int {
        match r {
            Ok(()) => OK,
            Err(m) => {
                self.log(ERROR, &m);
                ERROR
            }
        }
    }
}

/// Runs `f` on the component behind `c` (an error for NULL; a panic, which the lints forbid,
/// caught as fatal).
pub fn with<C: Component>(c: *mut c_void, f: impl FnOnce(&mut C) -> c_int) -> c_int {
    crate::guarded(|| match component::<C>(c) {
        Some(comp) => f(comp),
        None => ERROR,
    })
    .unwrap_or_else(|| {
        // The call stopped half-way: the instance is not to be trusted any more.
        if let Some(comp) = component::<C>(c) {
            comp.instance()
                .poison("a call panicked (a bug: please report it)");
            comp.log(
                FATAL,
                "a call panicked (a bug: please report it); the instance is failed",
            );
        }
        FATAL
    })
}

fn component<'a, C>(c: *mut c_void) -> Option<&'a mut C> {
    // SAFETY: a non-NULL `c` is a pointer this version's instantiate returned (Box::into_raw
    // of a C) and its free has not freed; the importer calls an instance from one thread at a
    // time, as the standard requires.
    unsafe { c.cast::<C>().as_mut() }
}

/// A string argument (`None` for NULL or not UTF-8).
pub fn string<'a>(s: *const c_char) -> Option<&'a str> {
    // SAFETY: a non-NULL string argument is NUL-terminated, as the standard requires.
    (!s.is_null())
        .then(|| unsafe { CStr::from_ptr(s) }.to_str().ok())
        .flatten()
}

/// An array argument of `n` elements (`None` for NULL with n > 0).
pub fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    // SAFETY: a non-NULL array argument holds n elements, as the standard requires.
    (!p.is_null()).then(|| unsafe { std::slice::from_raw_parts(p, n) })
}

/// An output array of `n` elements (`None` for NULL with n > 0).
pub fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    // SAFETY: as `slice`, and the importer does not alias the output array.
    (!p.is_null()).then(|| unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Gets the variables `vr[..n]` of type `ty` into the importer's array `out` of `m` elements
/// (FMI 2 passes n, FMI 3 its own count, checked by the caller), each converted by `convert`
/// to the array's type.
pub fn get<C: Component, T>(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    ty: Type,
    (out, m): (*mut T, usize),
    convert: impl Fn(f64) -> T,
) -> c_int {
    let mut out = slice_mut(out, m);
    with(c, |comp: &mut C| {
        let Some(vrs) = slice(vr, n) else {
            comp.log(ERROR, "a NULL value reference array");
            return ERROR;
        };
        for (i, &r) in vrs.iter().enumerate() {
            match comp.instance().get(r, ty) {
                Ok(v) => match out.as_deref_mut().and_then(|o| o.get_mut(i)) {
                    Some(slot) => *slot = convert(v),
                    None => {
                        comp.log(ERROR, "a NULL value array");
                        return ERROR;
                    }
                },
                Err(m) => {
                    comp.log(ERROR, &m);
                    return ERROR;
                }
            }
        }
        OK
    })
}

/// Sets the variables `vr[..n]` of type `ty` from the importer's array `values` of `m`
/// elements, each converted by `convert` to the model's f64.
pub fn set<C: Component, T: Copy>(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    ty: Type,
    (values, m): (*const T, usize),
    convert: impl Fn(T) -> f64,
) -> c_int {
    let values = slice(values, m);
    with(c, |comp: &mut C| {
        let Some(vrs) = slice(vr, n) else {
            comp.log(ERROR, "a NULL value reference array");
            return ERROR;
        };
        for (i, &r) in vrs.iter().enumerate() {
            let Some(&v) = values.and_then(|v| v.get(i)) else {
                comp.log(ERROR, "a NULL value array");
                return ERROR;
            };
            if let Err(m) = comp.instance().set(r, ty, convert(v)) {
                comp.log(ERROR, &m);
                return ERROR;
            }
        }
        OK
    })
}

/// A function the FMUs do not offer: `status` (an error, or Discard for a status query the
/// standard lets an FMU decline), logged.
pub fn unsupported<C: Component>(c: *mut c_void, what: &str, status: c_int) -> c_int {
    with(c, |comp: &mut C| {
        comp.log(
            status,
            &format!("{what} is not supported by this FMU (docs/fmu.md)"),
        );
        status
    })
}

/// Calls `f` on the instance and returns its status, the error logged.
pub fn call<C: Component>(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Result<(), String>) -> c_int {
    with(c, |comp: &mut C| {
        let r = f(comp.instance());
        comp.status(r)
    })
}
