//! The fmi2 C functions (FMI 2.0, co-simulation): each catches panics, checks its pointers and
//! reports errors through the importer's logger as `fmi2Error`.
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]
// The functions are FMI 2.0's, documented by the standard.
#![allow(missing_docs)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

use cranepy::error::panic_text;

use crate::config::{Config, FILE};
use crate::instance::{Instance, Phase, Sim};

type Status = c_int;
const OK: Status = 0;
const DISCARD: Status = 2;
const ERROR: Status = 3;
const FATAL: Status = 4;

const CO_SIMULATION: c_int = 1;

/// fmi2StatusKind.
const DO_STEP_STATUS: c_int = 0;
const LAST_SUCCESSFUL_TIME: c_int = 2;
const TERMINATED: c_int = 3;

type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// fmi2CallbackFunctions.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    component_environment: *mut c_void,
}

/// The log categories of modelDescription.xml's `LogCategories`.
const CATEGORIES: [&str; 3] = ["logEvents", "logStatusError", "logAll"];

/// What the C API hands out as fmi2Component.
struct Component {
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    logging: bool,
    /// Per category of [`CATEGORIES`], whether debug logging reports it.
    categories: [bool; 3],
    inst: Instance,
    /// The status of the last doStep.
    last_status: Status,
}

impl Component {
    fn log(&self, status: Status, category: &str, message: &str) {
        log_to(self.logger, self.env, &self.name, status, category, message);
    }

    fn log_event(&self, message: &str) {
        if self.logging && (self.categories[0] || self.categories[2]) {
            self.log(OK, "logEvents", message);
        }
    }

    /// Report `message` as an error (errors are always reported).
    fn error(&self, message: &str) -> Status {
        self.log(ERROR, "logStatusError", message);
        ERROR
    }
}

fn log_to(
    logger: Option<Logger>,
    env: *mut c_void,
    name: &CStr,
    status: Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let category = CString::new(category).unwrap_or_default();
    // The message goes as the argument of "%s": a '%' in it is not a format.
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    unsafe {
        logger(
            env,
            name.as_ptr(),
            status,
            category.as_ptr(),
            c"%s".as_ptr(),
            message.as_ptr(),
        )
    };
}

/// Run `f` on the component behind `c`: a null pointer is fatal, a panic an error; an `Err`
/// is logged as an error and fails the instance.
unsafe fn with(
    c: *mut c_void,
    what: &str,
    f: impl FnOnce(&mut Component) -> Result<Status, String>,
) -> Status {
    if c.is_null() {
        return FATAL;
    }
    let comp = &mut *(c as *mut Component);
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            comp.inst.fail();
            comp.error(&format!("{what}: {message}"))
        }
        Err(payload) => {
            comp.inst.fail();
            comp.error(&format!(
                "{what}: internal error (please report it): {}",
                panic_text(payload.as_ref())
            ))
        }
    }
}

/// As [`with`], for a call whose error does not fail the instance (a bad variable in a get or
/// set leaves the run as it was).
unsafe fn with_soft(
    c: *mut c_void,
    what: &str,
    f: impl FnOnce(&mut Component) -> Result<Status, String>,
) -> Status {
    if c.is_null() {
        return FATAL;
    }
    let comp = &mut *(c as *mut Component);
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => comp.error(&format!("{what}: {message}")),
        Err(payload) => {
            comp.inst.fail();
            comp.error(&format!(
                "{what}: internal error (please report it): {}",
                panic_text(payload.as_ref())
            ))
        }
    }
}

unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err("a null array".into())
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err("a null array".into())
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

unsafe fn text(p: *const c_char) -> Option<String> {
    (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
}

/// The folder a `file:` URI names (`file:///a/b%20c`, `file:/a/b`, `file://localhost/a/b`).
fn uri_path(uri: &str) -> Result<std::path::PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .ok_or_else(|| format!("fmuResourceLocation {uri:?}: a file: URI expected"))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap_or("");
            if let Ok(v) = u8::from_str_radix(hex, 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let path =
        String::from_utf8(out).map_err(|_| format!("fmuResourceLocation {uri:?}: not UTF-8"))?;
    // A Windows path in a URI: file:///C:/x.
    let path = match path.as_bytes() {
        [b'/', d, b':', ..] if d.is_ascii_alphabetic() && cfg!(windows) => path[1..].to_string(),
        _ => path,
    };
    Ok(std::path::PathBuf::from(path))
}

fn load(resources: &str, guid: &str) -> Result<Config, String> {
    let path = uri_path(resources)?.join(FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let config = Config::from_json(&text)?;
    if config.guid != guid {
        return Err(format!(
            "fmuGUID {guid:?} is not this FMU's ({:?}): the binary and resources/{FILE} belong \
             to another FMU",
            config.guid
        ));
    }
    Ok(config)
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
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    n_categories: usize,
    categories: *const *const c_char,
) -> Status {
    with_soft(c, "fmi2SetDebugLogging", |comp| {
        let names = slice(categories, n_categories)?;
        let mut on = [n_categories == 0; 3];
        for &p in names {
            let name = text(p).ok_or("a null category")?;
            let k = CATEGORIES.iter().position(|c| *c == name).ok_or_else(|| {
                format!("unknown log category {name:?}; the categories: {CATEGORIES:?}")
            })?;
            on[k] = true;
        }
        comp.logging = logging_on != 0;
        comp.categories = on;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let made = catch_unwind(AssertUnwindSafe(|| {
        let (logger, env) = match functions.as_ref() {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let name = CString::new(text(instance_name).unwrap_or_default()).unwrap_or_default();
        let fail = |message: String| {
            log_to(
                logger,
                env,
                &name,
                ERROR,
                "logStatusError",
                &format!("fmi2Instantiate: {message}"),
            );
            std::ptr::null_mut()
        };
        if instance_name.is_null() {
            return fail("instanceName is null".into());
        }
        if fmu_type != CO_SIMULATION {
            return fail(format!(
                "fmuType {fmu_type}: this FMU is for co-simulation (fmi2CoSimulation) only"
            ));
        }
        let (Some(guid), Some(resources)) = (text(guid), text(resource_location)) else {
            return fail("fmuGUID or fmuResourceLocation is null".into());
        };
        match load(&resources, &guid) {
            Ok(config) => Box::into_raw(Box::new(Component {
                name: name.clone(),
                logger,
                env,
                logging: logging_on != 0,
                categories: [true; 3],
                inst: Instance::new(Arc::new(config)),
                last_status: OK,
            })) as *mut c_void,
            Err(message) => fail(message),
        }
    }));
    made.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(Box::from_raw(c as *mut Component))
        }));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> Status {
    with(c, "fmi2SetupExperiment", |comp| {
        let stop = (stop_time_defined != 0).then_some(stop_time);
        comp.inst.setup_experiment(start_time, stop).map(|()| OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, "fmi2EnterInitializationMode", |comp| {
        comp.inst.enter_initialization().map(|()| OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, "fmi2ExitInitializationMode", |comp| {
        comp.inst.exit_initialization().map(|()| OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, "fmi2Terminate", |comp| {
        comp.inst.terminate().map(|()| OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, "fmi2Reset", |comp| {
        comp.inst.reset();
        comp.last_status = OK;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *mut f64,
) -> Status {
    with_soft(c, "fmi2GetReal", |comp| {
        let (vr, value) = (slice(vr, nvr)?, slice_mut(value, nvr)?);
        for (r, v) in vr.iter().zip(value.iter_mut()) {
            *v = comp.inst.get_real(*r)?;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *const f64,
) -> Status {
    with_soft(c, "fmi2SetReal", |comp| {
        if matches!(comp.inst.phase(), Phase::Error | Phase::Terminated) {
            return Err(format!("not allowed in phase {:?}", comp.inst.phase()));
        }
        let (vr, value) = (slice(vr, nvr)?, slice(value, nvr)?);
        for (r, v) in vr.iter().zip(value) {
            comp.inst.set_real(*r, *v)?;
        }
        Ok(OK)
    })
}

/// Get or set of a type the FMU has no variables of: nothing to do for none, an error else.
unsafe fn none_of(c: *mut c_void, what: &str, kind: &str, vr: *const c_uint, nvr: usize) -> Status {
    with_soft(c, what, |_| {
        let vr = slice(vr, nvr)?;
        match vr.first() {
            None => Ok(OK),
            Some(r) => Err(format!(
                "no {kind} variable has value reference {r} (this FMU has Real variables only)"
            )),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    _value: *mut c_int,
) -> Status {
    none_of(c, "fmi2GetInteger", "Integer", vr, nvr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    _value: *mut c_int,
) -> Status {
    none_of(c, "fmi2GetBoolean", "Boolean", vr, nvr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    _value: *mut *const c_char,
) -> Status {
    none_of(c, "fmi2GetString", "String", vr, nvr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    _value: *const c_int,
) -> Status {
    none_of(c, "fmi2SetInteger", "Integer", vr, nvr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    _value: *const c_int,
) -> Status {
    none_of(c, "fmi2SetBoolean", "Boolean", vr, nvr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    _value: *const *const c_char,
) -> Status {
    none_of(c, "fmi2SetString", "String", vr, nvr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with_soft(c, "fmi2GetFMUstate", |comp| {
        let state = state.as_mut().ok_or("FMUstate is null")?;
        let copy = comp.inst.state();
        if state.is_null() {
            *state = Box::into_raw(Box::new(copy)) as *mut c_void;
        } else {
            // A state given back to be overwritten.
            *(*state as *mut Sim) = copy;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Status {
    with_soft(c, "fmi2SetFMUstate", |comp| {
        let state = (state as *const Sim).as_ref().ok_or("FMUstate is null")?;
        comp.inst.set_state(state);
        comp.last_status = OK;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with_soft(c, "fmi2FreeFMUstate", |_| {
        if let Some(state) = state.as_mut() {
            if !state.is_null() {
                drop(Box::from_raw(*state as *mut Sim));
                *state = std::ptr::null_mut();
            }
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
    with_soft(c, "fmi2SerializedFMUstateSize", |comp| {
        let state = (state as *const Sim).as_ref().ok_or("FMUstate is null")?;
        let size = size.as_mut().ok_or("size is null")?;
        *size = comp.inst.serialize(state).len();
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Status {
    with_soft(c, "fmi2SerializeFMUstate", |comp| {
        let state = (state as *const Sim).as_ref().ok_or("FMUstate is null")?;
        let data = comp.inst.serialize(state);
        if data.len() != size {
            return Err(format!(
                "size {size}: the state takes {} bytes (fmi2SerializedFMUstateSize)",
                data.len()
            ));
        }
        let out = slice_mut(bytes as *mut u8, size)?;
        out.copy_from_slice(&data);
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Status {
    with_soft(c, "fmi2DeSerializeFMUstate", |comp| {
        let state = state.as_mut().ok_or("FMUstate is null")?;
        let data = slice(bytes as *const u8, size)?;
        let sim = comp.inst.deserialize(data)?;
        if state.is_null() {
            *state = Box::into_raw(Box::new(sim)) as *mut c_void;
        } else {
            *(*state as *mut Sim) = sim;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknown: *const c_uint,
    _n_unknown: usize,
    _known: *const c_uint,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Status {
    with_soft(c, "fmi2GetDirectionalDerivative", |_| {
        Err(
            "this FMU provides no directional derivatives (providesDirectionalDerivative=false)"
                .into(),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _nvr: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Status {
    with_soft(c, "fmi2SetRealInputDerivatives", |_| {
        Err("this FMU holds its inputs constant over a step (canInterpolateInputs=false)".into())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _nvr: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Status {
    with_soft(c, "fmi2GetRealOutputDerivatives", |_| {
        Err("this FMU provides no output derivatives (maxOutputDerivativeOrder=0)".into())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: c_int,
) -> Status {
    with(c, "fmi2DoStep", |comp| {
        let result = comp
            .inst
            .do_step(current_communication_point, communication_step_size);
        comp.last_status = if result.is_ok() { OK } else { ERROR };
        for e in result? {
            comp.log_event(&format!(
                "event at t = {:?} s: joint {} {} -> {} ({})",
                e.t,
                e.joint,
                e.from.label(),
                e.to.label(),
                e.kind.label()
            ));
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
    with_soft(c, "fmi2CancelStep", |_| {
        Err(
            "no step is pending: fmi2DoStep returns when the step is done (never fmi2Pending)"
                .into(),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, kind: c_int, value: *mut Status) -> Status {
    with_soft(c, "fmi2GetStatus", |comp| {
        let value = value.as_mut().ok_or("value is null")?;
        match kind {
            DO_STEP_STATUS => {
                *value = comp.last_status;
                Ok(OK)
            }
            _ => Ok(DISCARD),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Status {
    with_soft(c, "fmi2GetRealStatus", |comp| {
        let value = value.as_mut().ok_or("value is null")?;
        match kind {
            LAST_SUCCESSFUL_TIME => {
                *value = comp.inst.time();
                Ok(OK)
            }
            _ => Ok(DISCARD),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> Status {
    with_soft(c, "fmi2GetIntegerStatus", |_| Ok(DISCARD))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> Status {
    with_soft(c, "fmi2GetBooleanStatus", |_| {
        let value = value.as_mut().ok_or("value is null")?;
        match kind {
            TERMINATED => {
                // The FMU never asks to end the simulation.
                *value = 0;
                Ok(OK)
            }
            _ => Ok(DISCARD),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Status {
    // Its only kind is fmi2PendingStatus, and no step is ever pending.
    with_soft(c, "fmi2GetStringStatus", |_| Ok(DISCARD))
}
