//! FMI 2.0 co-simulation: the `fmi2*` C functions over [`Instance`].
//!
//! Functions for what the FMUs do not offer (FMU states, directional derivatives, input
//! derivatives, asynchronous steps, model exchange) are exported, as the standard requires,
//! and return `fmi2Error` with a message.

use crate::abi::{self, call, string, Component, DISCARD, ERROR, OK};
use crate::instance::Instance;
use crate::variables::Type;
use std::ffi::{c_char, c_int, c_void, CStr, CString};

const CO_SIMULATION: c_int = 1;

/// fmi2CallbackLogger: printf-like (the message is a format; ours escape `%`).
type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// fmi2CallbackFunctions.
#[repr(C)]
pub struct Callbacks {
    logger: Option<Logger>,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    environment: *mut c_void,
}

struct Fmi2 {
    instance: Instance,
    name: CString,
    logger: Option<Logger>,
    environment: *mut c_void,
}

impl Component for Fmi2 {
    fn instance(&mut self) -> &mut Instance {
        &mut self.instance
    }

    fn log(&self, status: c_int, message: &str) {
        log_with(self.logger, self.environment, &self.name, status, message);
    }
}

fn log_with(logger: Option<Logger>, environment: *mut c_void, name: &CStr, status: c_int, message: &str) {
    let Some(logger) = logger else { return };
    let category = if status >= ERROR {
        c"logStatusError"
    } else {
        c"logAll"
    };
    let text = CString::new(message.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
    // SAFETY: the importer's logger, called with NUL-terminated strings that outlive the call;
    // the message has no conversion specifications left (every % doubled), so no variadic
    // argument is read.
    unsafe {
        logger(
            environment,
            name.as_ptr(),
            status,
            category.as_ptr(),
            text.as_ptr(),
        )
    };
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const Callbacks,
    _visible: c_int,
    _logging_on: c_int,
) -> *mut c_void {
    crate::guarded(|| {
        // SAFETY: NULL or the importer's callbacks, valid for the call (copied here).
        let (logger, environment) = unsafe { functions.as_ref() }
            .map_or((None, std::ptr::null_mut()), |f| (f.logger, f.environment));
        let name = CString::new(string(instance_name).unwrap_or("offshore-crane")).unwrap_or_default();
        let made = if fmu_type != CO_SIMULATION {
            Err(format!(
                "fmuType = {fmu_type} is not allowed: these FMUs are co-simulation only (fmi2CoSimulation = 1)"
            ))
        } else {
            string(guid)
                .ok_or_else(|| "fmuGUID is NULL or not UTF-8".to_string())
                .and_then(|t| crate::instantiate(t, string(resource_location)))
        };
        match made {
            Ok(instance) => Box::into_raw(Box::new(Fmi2 {
                instance,
                name,
                logger,
                environment,
            }))
            .cast::<c_void>(),
            Err(m) => {
                log_with(logger, environment, &name, ERROR, &m);
                std::ptr::null_mut()
            }
        }
    })
    .unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: a pointer fmi2Instantiate returned, freed once (the importer's contract).
        drop(unsafe { Box::from_raw(c.cast::<Fmi2>()) });
    }
}

#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    _on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    abi::with(c, |_: &mut Fmi2| OK)
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> c_int {
    call::<Fmi2>(c, |i| i.setup(start_time))
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    call::<Fmi2>(c, Instance::enter_initialization)
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    call::<Fmi2>(c, Instance::exit_initialization)
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    call::<Fmi2>(c, |i| {
        i.terminate();
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
    call::<Fmi2>(c, |i| {
        i.reset();
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const u32, n: usize, value: *mut f64) -> c_int {
    abi::get::<Fmi2, _>(c, vr, n, Type::Real, (value, n), |v| v)
}

#[no_mangle]
pub extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> c_int {
    abi::get::<Fmi2, _>(c, vr, n, Type::Integer, (value, n), |v| v as c_int)
}

#[no_mangle]
pub extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> c_int {
    abi::get::<Fmi2, _>(c, vr, n, Type::Boolean, (value, n), |v| c_int::from(v != 0.0))
}

#[no_mangle]
pub extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const u32, n: usize, value: *const f64) -> c_int {
    abi::set::<Fmi2, _>(c, vr, n, Type::Real, (value, n), |x| x)
}

#[no_mangle]
pub extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> c_int {
    abi::set::<Fmi2, _>(c, vr, n, Type::Integer, (value, n), f64::from)
}

#[no_mangle]
pub extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> c_int {
    abi::set::<Fmi2, _>(c, vr, n, Type::Boolean, (value, n), |x| {
        if x != 0 {
            1.0
        } else {
            0.0
        }
    })
}

fn no_strings(c: *mut c_void, n: usize) -> c_int {
    call::<Fmi2>(c, |_| {
        if n == 0 {
            Ok(())
        } else {
            Err("this FMU has no String variables".to_string())
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *mut *const c_char,
) -> c_int {
    no_strings(c, n)
}

#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *const *const c_char,
) -> c_int {
    no_strings(c, n)
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> c_int {
    call::<Fmi2>(c, |i| i.step(t, h))
}

// The status queries of an asynchronous step, which these FMUs never take: Discard, as the
// standard lets an FMU answer.
macro_rules! no_status {
    ($($name:ident),* $(,)?) => {$(
        #[no_mangle]
        pub extern "C" fn $name(c: *mut c_void) -> c_int {
            abi::unsupported::<Fmi2>(c, stringify!($name), DISCARD)
        }
    )*};
}

no_status!(
    fmi2GetStatus,
    fmi2GetIntegerStatus,
    fmi2GetBooleanStatus,
    fmi2GetStringStatus
);

/// fmi2LastSuccessfulTime: the time the last step reached.
const LAST_SUCCESSFUL_TIME: c_int = 2;

#[no_mangle]
pub extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    abi::with(c, |comp: &mut Fmi2| {
        if kind != LAST_SUCCESSFUL_TIME || value.is_null() {
            return DISCARD;
        }
        // SAFETY: checked non-NULL; the importer's double.
        unsafe { *value = comp.instance.time() };
        OK
    })
}

// The functions the FMUs do not offer, declared with the instance argument only: the
// importer's further arguments are ignored, which every C calling convention the binaries are
// built for (System V, AAPCS64, Windows x64: the caller owns its arguments) allows.
macro_rules! unsupported {
    ($($name:ident),* $(,)?) => {$(
        #[no_mangle]
        pub extern "C" fn $name(c: *mut c_void) -> c_int {
            abi::unsupported::<Fmi2>(c, stringify!($name), ERROR)
        }
    )*};
}

unsupported!(
    fmi2GetFMUstate,
    fmi2SetFMUstate,
    fmi2FreeFMUstate,
    fmi2SerializedFMUstateSize,
    fmi2SerializeFMUstate,
    fmi2DeSerializeFMUstate,
    fmi2GetDirectionalDerivative,
    fmi2SetRealInputDerivatives,
    fmi2GetRealOutputDerivatives,
    fmi2CancelStep,
    fmi2EnterEventMode,
    fmi2NewDiscreteStates,
    fmi2EnterContinuousTimeMode,
    fmi2CompletedIntegratorStep,
    fmi2SetTime,
    fmi2SetContinuousStates,
    fmi2GetDerivatives,
    fmi2GetEventIndicators,
    fmi2GetContinuousStates,
    fmi2GetNominalsOfContinuousStates,
);
