//! FMI 3.0 co-simulation: the `fmi3*` C functions over [`Instance`].
//!
//! The standard has every FMU export every function; those for what these FMUs do not offer
//! (model exchange, scheduled execution, event mode, clocks, the other integer and float
//! widths, binaries, FMU states, derivatives, configuration mode) return `fmi3Error` with a
//! message, or NULL for the other kinds' instantiation.

use crate::abi::{self, call, string, Component, ERROR, OK};
use crate::instance::Instance;
use crate::variables::Type;
use std::ffi::{c_char, c_int, c_void, CString};

/// fmi3LogMessageCallback.
type Logger = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

struct Fmi3 {
    instance: Instance,
    logger: Option<Logger>,
    environment: *mut c_void,
    /// FMI 3.0: with logging off the FMU does not call the logger (errors still return their
    /// status).
    logging: bool,
}

impl Component for Fmi3 {
    fn instance(&mut self) -> &mut Instance {
        &mut self.instance
    }

    fn log(&self, status: c_int, message: &str) {
        if self.logging {
            log_with(self.logger, self.environment, status, message);
        }
    }
}

fn log_with(logger: Option<Logger>, environment: *mut c_void, status: c_int, message: &str) {
    let Some(logger) = logger else { return };
    let category = if status >= ERROR {
        c"logStatusError"
    } else {
        c"logEvents"
    };
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the importer's callback, with NUL-terminated strings that outlive the call.
    unsafe { logger(environment, status, category.as_ptr(), text.as_ptr()) };
}

/// The value references of a get or set, refused unless there is one value per reference
/// (every variable is a scalar).
fn scalars(n: usize, n_values: usize) -> Result<(), String> {
    if n_values == n {
        Ok(())
    } else {
        Err(format!(
            "nValues = {n_values} is not allowed: every variable is a scalar, so it must equal nValueReferences = {n}"
        ))
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn fmi3InstantiateCoSimulation(
    _instance_name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const u32,
    _n_required_intermediate: usize,
    environment: *mut c_void,
    logger: Option<Logger>,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    crate::guarded(|| {
        let made = if event_mode_used {
            Err("eventModeUsed = true is not allowed: these FMUs have no event mode".to_string())
        } else {
            string(token)
                .ok_or_else(|| "instantiationToken is NULL or not UTF-8".to_string())
                .and_then(|t| crate::instantiate(t, string(resource_path)))
        };
        match made {
            Ok(instance) => Box::into_raw(Box::new(Fmi3 {
                instance,
                logger,
                environment,
                logging: logging_on,
            }))
            .cast::<c_void>(),
            Err(m) => {
                if logging_on {
                    log_with(logger, environment, ERROR, &m);
                }
                std::ptr::null_mut()
            }
        }
    })
    .unwrap_or(std::ptr::null_mut())
}

/// Model exchange: not offered (NULL, and a logged message when logging is on).
#[no_mangle]
pub extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    environment: *mut c_void,
    logger: Option<Logger>,
) -> *mut c_void {
    not_offered("model exchange", logging_on, environment, logger)
}

/// Scheduled execution: not offered (NULL, and a logged message when logging is on).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    environment: *mut c_void,
    logger: Option<Logger>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> *mut c_void {
    not_offered("scheduled execution", logging_on, environment, logger)
}

fn not_offered(
    what: &str,
    logging_on: bool,
    environment: *mut c_void,
    logger: Option<Logger>,
) -> *mut c_void {
    if logging_on {
        let m =
            format!("{what} is not offered: these FMUs are co-simulation only (fmi3InstantiateCoSimulation)");
        crate::guarded(|| log_with(logger, environment, ERROR, &m));
    }
    std::ptr::null_mut()
}

#[no_mangle]
pub extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: a pointer fmi3InstantiateCoSimulation returned, freed once.
        drop(unsafe { Box::from_raw(c.cast::<Fmi3>()) });
    }
}

#[no_mangle]
pub extern "C" fn fmi3SetDebugLogging(
    c: *mut c_void,
    on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    abi::with(c, |comp: &mut Fmi3| {
        comp.logging = on;
        OK
    })
}

#[no_mangle]
pub extern "C" fn fmi3EnterInitializationMode(
    c: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> c_int {
    call::<Fmi3>(c, |i| i.setup(start_time).and_then(|()| i.enter_initialization()))
}

#[no_mangle]
pub extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> c_int {
    call::<Fmi3>(c, Instance::exit_initialization)
}

#[no_mangle]
pub extern "C" fn fmi3Terminate(c: *mut c_void) -> c_int {
    call::<Fmi3>(c, |i| {
        i.terminate();
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi3Reset(c: *mut c_void) -> c_int {
    call::<Fmi3>(c, |i| {
        i.reset();
        Ok(())
    })
}

/// FMI 3's getters: one value per variable (`n_values` = n: the FMUs have no arrays).
fn get<T>(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    ty: Type,
    out: (*mut T, usize),
    convert: impl Fn(f64) -> T,
) -> c_int {
    match scalars(n, out.1) {
        Ok(()) => abi::get::<Fmi3, T>(c, vr, n, ty, out, convert),
        Err(m) => call::<Fmi3>(c, |_| Err(m)),
    }
}

/// FMI 3's setters, as [`get`].
fn set<T: Copy>(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    ty: Type,
    values: (*const T, usize),
    convert: impl Fn(T) -> f64,
) -> c_int {
    match scalars(n, values.1) {
        Ok(()) => abi::set::<Fmi3, T>(c, vr, n, ty, values, convert),
        Err(m) => call::<Fmi3>(c, |_| Err(m)),
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetFloat64(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut f64,
    m: usize,
) -> c_int {
    get(c, vr, n, Type::Real, (value, m), |v| v)
}

#[no_mangle]
pub extern "C" fn fmi3GetInt32(c: *mut c_void, vr: *const u32, n: usize, value: *mut i32, m: usize) -> c_int {
    get(c, vr, n, Type::Integer, (value, m), |v| v as i32)
}

#[no_mangle]
pub extern "C" fn fmi3GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut bool,
    m: usize,
) -> c_int {
    get(c, vr, n, Type::Boolean, (value, m), |v| v != 0.0)
}

#[no_mangle]
pub extern "C" fn fmi3SetFloat64(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const f64,
    m: usize,
) -> c_int {
    set(c, vr, n, Type::Real, (value, m), |x| x)
}

#[no_mangle]
pub extern "C" fn fmi3SetInt32(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const i32,
    m: usize,
) -> c_int {
    set(c, vr, n, Type::Integer, (value, m), f64::from)
}

#[no_mangle]
pub extern "C" fn fmi3SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const u8,
    m: usize,
) -> c_int {
    // Read as bytes: a C bool array holding a byte other than 0 or 1 would be undefined
    // behaviour as Rust's bool; any nonzero byte is true, as C reads it.
    set(c, vr, n, Type::Boolean, (value, m), |x| {
        if x != 0 {
            1.0
        } else {
            0.0
        }
    })
}

#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn fmi3DoStep(
    c: *mut c_void,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    abi::with(c, |comp: &mut Fmi3| {
        let r = comp.instance.step(t, h);
        let status = comp.status(r);
        let now = comp.instance.time();
        // SAFETY: each is NULL or the importer's output, written once.
        unsafe {
            for flag in [event_handling_needed, early_return] {
                if let Some(f) = flag.as_mut() {
                    *f = false;
                }
            }
            if let Some(f) = terminate_simulation.as_mut() {
                *f = status != OK;
            }
            if let Some(v) = last_successful_time.as_mut() {
                *v = now;
            }
        }
        status
    })
}

// The functions the FMUs do not offer: an error, logged. Declared with the instance argument
// only: the importer's further arguments are ignored, which every C calling convention the
// binaries are built for (System V, AAPCS64, Windows x64: the caller owns its arguments) allows.
macro_rules! unsupported {
    ($($name:ident),* $(,)?) => {$(
        #[no_mangle]
        pub extern "C" fn $name(c: *mut c_void) -> c_int {
            abi::unsupported::<Fmi3>(c, stringify!($name), ERROR)
        }
    )*};
}

unsupported!(
    fmi3EnterEventMode,
    fmi3GetFloat32,
    fmi3GetInt8,
    fmi3GetUInt8,
    fmi3GetInt16,
    fmi3GetUInt16,
    fmi3GetUInt32,
    fmi3GetInt64,
    fmi3GetUInt64,
    fmi3GetString,
    fmi3GetBinary,
    fmi3GetClock,
    fmi3SetFloat32,
    fmi3SetInt8,
    fmi3SetUInt8,
    fmi3SetInt16,
    fmi3SetUInt16,
    fmi3SetUInt32,
    fmi3SetInt64,
    fmi3SetUInt64,
    fmi3SetString,
    fmi3SetBinary,
    fmi3SetClock,
    fmi3GetNumberOfVariableDependencies,
    fmi3GetVariableDependencies,
    fmi3GetFMUState,
    fmi3SetFMUState,
    fmi3FreeFMUState,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState,
    fmi3GetDirectionalDerivative,
    fmi3GetAdjointDerivative,
    fmi3EnterConfigurationMode,
    fmi3ExitConfigurationMode,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3EvaluateDiscreteStates,
    fmi3UpdateDiscreteStates,
    fmi3EnterContinuousTimeMode,
    fmi3CompletedIntegratorStep,
    fmi3SetTime,
    fmi3SetContinuousStates,
    fmi3GetContinuousStateDerivatives,
    fmi3GetEventIndicators,
    fmi3GetContinuousStates,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetNumberOfEventIndicators,
    fmi3GetNumberOfContinuousStates,
    fmi3EnterStepMode,
    fmi3GetOutputDerivatives,
    fmi3ActivateModelPartition,
);
