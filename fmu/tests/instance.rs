//! The FMU's core without an importer: an instance's run is the engine's stepping simulator's,
//! its state round-trips bit for bit (copied and serialised), bad calls are errors, and the C
//! functions refuse null pointers and bad resources without crashing.

use std::borrow::Cow;
use std::ffi::{c_void, CString};
use std::sync::Arc;

use cranepy::scenario::ScenarioData;
use cranepy::simulate::{servo_drives, Control, Stepper};
use cranepy_fmu::{ffi, Config, Instance};

/// The paper's crane with its slew a servo (the engine's JSON, as `Scenario.to_engine()` writes it).
const SCENARIO: &str = r#"{"bodies": [{"dims": [0.1, 0.15, 1.0], "density": 7700.0}, {"dims": [0.15, 0.1, 0.9], "density": 7700.0}, {"dims": [3.0, 0.4, 0.6], "density": 900.0}],
 "joints": [{"name": "omega", "coordinate": "theta1", "axis": [0.0, 1.0, 0.0], "damping": 0.0, "friction": {"static": 0.2, "kinetic": 0.1, "journal_radius": 0.05, "ring_outer_radius": 0.06, "stick_band": 1e-06, "ring": true, "friction_circle": true, "brake_static": 0.0, "brake_kinetic": 0.0}},
            {"name": "P", "coordinate": "theta2", "axis": [1.0, 0.0, 0.0], "damping": 0.0, "friction": {"static": 0.3, "kinetic": 0.2, "journal_radius": 0.04, "ring_outer_radius": 0.05, "stick_band": 1e-06, "ring": true, "friction_circle": true, "brake_static": 0.0, "brake_kinetic": 0.0}},
            {"name": "Q", "coordinate": "Phi", "axis": [0.0, 0.0, 1.0], "drive": {"kind": "trapezoid", "start": 7.0, "end": 10.0, "peak": 0.5, "ramp": 0.5}, "drive_field": "rotation", "angle0": 0.0, "angle0_field": "Phi0", "damping": 0.0}],
 "boom_radius": 2.898, "boom_height": 5.298,
 "slew": {"kind": "servo", "accel": 0.25, "lag": 0.0, "v_max": null, "times": [], "commands": [], "initial": 0.0, "start": null},
 "phi0": 0.0, "initial": {"theta1": 0.0, "theta2": 0.0, "dtheta1": 0.0, "dtheta2": 0.0}, "wind": null, "friction": true,
 "t_end": 4.0, "output_step": 0.01, "output_times": null, "rtol": 1e-10, "atol": 1e-12, "max_step": 0.2, "min_step": 1e-12,
 "event_tolerance": 1e-12, "max_rows": 10000000.0, "max_steps": 100000000.0, "error_estimate": null, "method": "rk4"}"#;

fn config_text(guid: &str) -> String {
    format!(
        r#"{{"format": 1, "guid": "{guid}", "scenario": {SCENARIO},
  "inputs": [{{"vr": 0, "name": "slew", "drive": "slew", "start": 0.0}}],
  "outputs": [{{"vr": 1, "name": "theta1"}}, {{"vr": 2, "name": "theta2"}}, {{"vr": 3, "name": "F_P_axial"}}],
  "parameters": [{{"vr": 4, "name": "joints.omega.static", "pointers": ["/joints/0/friction/static"], "start": 0.2}},
                 {{"vr": 5, "name": "bodies[2].density", "pointers": ["/bodies/2/density"], "start": 900.0}}]}}"#
    )
}

fn config() -> Arc<Config> {
    Arc::new(Config::from_json(&config_text("{test}")).unwrap())
}

fn command(t: f64) -> f64 {
    0.2 * (2.0 * std::f64::consts::PI * t / 1.7).sin() + 0.05
}

fn started(params: &[(u32, f64)]) -> Instance {
    let mut inst = Instance::new(config());
    inst.setup_experiment(0.0, Some(4.0)).unwrap();
    inst.enter_initialization().unwrap();
    for &(vr, v) in params {
        inst.set_real(vr, v).unwrap();
    }
    inst.exit_initialization().unwrap();
    inst
}

/// n steps of h from t; the outputs after each, as bits.
fn steps(inst: &mut Instance, t: &mut f64, h: f64, n: usize) -> Vec<u64> {
    let mut out = Vec::new();
    for _ in 0..n {
        inst.set_real(0, command(*t)).unwrap();
        inst.do_step(*t, h).unwrap();
        *t += h;
        for vr in 1..=3 {
            out.push(inst.get_real(vr).unwrap().to_bits());
        }
    }
    out
}

#[test]
fn a_run_is_the_steppers_given_the_same_commands() {
    let mut inst = started(&[]);
    let (mut t, h) = (0.0, 1e-3);
    let got = steps(&mut inst, &mut t, h, 1500);
    let p = ScenarioData::from_json(SCENARIO)
        .unwrap()
        .prepare()
        .unwrap();
    let mut settings = p.settings.clone();
    settings.output_times = Some(vec![0.0]);
    settings.max_steps = usize::MAX;
    let slew = servo_drives(&p.chain)[0].1;
    let mut run = Stepper::new(Cow::Owned(p.chain), &p.q0, &p.qd0, &settings).unwrap();
    let names = run.columns().names();
    let cols: Vec<usize> = ["theta1", "theta2", "F_P_axial"]
        .iter()
        .map(|n| names.iter().position(|x| x == n).unwrap())
        .collect();
    let (mut t, mut want) = (0.0, Vec::new());
    for _ in 0..1500 {
        run.command(slew, "slew", command(t)).unwrap();
        t += h;
        run.advance(t, &mut |_| Control::Continue).unwrap();
        want.extend(cols.iter().map(|&c| run.state()[c].to_bits()));
    }
    assert_eq!(got, want);
    assert!(f64::from_bits(got[got.len() - 3]).abs() > 1e-3, "it moved");
}

#[test]
fn the_state_round_trips_bit_for_bit_copied_and_serialised() {
    let mut inst = started(&[(5, 800.0)]);
    let (mut t, h) = (0.0, 1e-3);
    steps(&mut inst, &mut t, h, 700);
    let state = inst.state();
    let t0 = t;
    let a = steps(&mut inst, &mut t, h, 500);
    inst.set_state(&state);
    let mut t = t0;
    let b = steps(&mut inst, &mut t, h, 500);
    assert_eq!(a, b);
    let bytes = inst.serialize(&state);
    let mut fresh = Instance::new(config());
    let restored = fresh.deserialize(&bytes).unwrap();
    fresh.set_state(&restored);
    let mut t = t0;
    assert_eq!(steps(&mut fresh, &mut t, h, 500), a);
    // Every prefix of the bytes, and a flipped phase, is refused (no panic).
    for n in 0..bytes.len() {
        assert!(fresh.deserialize(&bytes[..n]).is_err(), "{n} bytes");
    }
    let mut other = bytes.clone();
    other.push(0);
    assert!(fresh.deserialize(&other).is_err());
    let another = Instance::new(Arc::new(
        Config::from_json(&config_text("{another}")).unwrap(),
    ));
    assert!(another.deserialize(&bytes).err().unwrap().contains("guid"));
    // The last call is the advance to t0: a time that is not finite, or goes back, is refused
    // before any replay (a NaN would otherwise replay to t_end in one call).
    let n = bytes.len();
    assert_eq!(&bytes[n - 8..], &t0.to_le_bytes());
    for bad in [f64::NAN, f64::INFINITY, 0.0] {
        let mut forged = bytes.clone();
        forged[n - 8..].copy_from_slice(&bad.to_le_bytes());
        assert!(fresh.deserialize(&forged).is_err(), "{bad}");
    }
}

#[test]
fn a_held_input_keeps_the_history_short_and_the_state_exact() {
    let mut inst = started(&[]);
    let (mut t, h) = (0.0, 1e-3);
    for k in 0..1200 {
        // The command changes twice; between, the steps are advances only.
        let u = if (300..700).contains(&k) { 0.2 } else { 0.0 };
        inst.set_real(0, u).unwrap();
        inst.do_step(t, h).unwrap();
        t += h;
    }
    assert_eq!(inst.log().len(), 6, "{:?}", inst.log());
    let state = inst.state();
    let bytes = inst.serialize(&state);
    let t0 = t;
    let a = steps(&mut inst, &mut t, h, 300);
    let mut fresh = Instance::new(config());
    let restored = fresh.deserialize(&bytes).unwrap();
    fresh.set_state(&restored);
    let mut t = t0;
    assert_eq!(steps(&mut fresh, &mut t, h, 300), a);
}

#[test]
fn bad_calls_are_errors() {
    let mut inst = Instance::new(config());
    assert!(inst.get_real(1).unwrap_err().contains("initialisation"));
    assert!(inst.do_step(0.0, 1e-3).is_err());
    assert!(inst.set_real(1, 0.0).unwrap_err().contains("output"));
    assert!(inst.set_real(99, 0.0).unwrap_err().contains("99"));
    assert!(inst.set_real(0, f64::NAN).unwrap_err().contains("finite"));
    // A bad parameter: the engine's message names the field.
    inst.setup_experiment(0.0, Some(4.0)).unwrap();
    inst.enter_initialization().unwrap();
    inst.set_real(4, 0.05).unwrap(); // below the kinetic coefficient, 0.1
    let e = inst.exit_initialization().unwrap_err();
    assert!(e.contains("joints.omega"), "{e}");
    let mut inst = started(&[]);
    assert!(inst.set_real(4, 0.3).unwrap_err().contains("fixed"));
    inst.do_step(0.0, 0.5).unwrap();
    assert!(inst
        .do_step(0.4, 0.1)
        .unwrap_err()
        .contains("currentCommunicationPoint"));
    assert!(inst.do_step(0.5, 4.0).unwrap_err().contains("stopTime"));
    assert!(inst.do_step(0.5, 0.0).is_err());
}

#[test]
fn the_c_functions_refuse_null_and_bad_resources() {
    unsafe {
        assert_eq!(ffi::fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1), 4);
        assert_eq!(ffi::fmi2ExitInitializationMode(std::ptr::null_mut()), 4);
        ffi::fmi2FreeInstance(std::ptr::null_mut());
        let name = CString::new("x").unwrap();
        let guid = CString::new("{test}").unwrap();
        let nowhere = CString::new("file:///nonexistent/resources").unwrap();
        let c = ffi::fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            nowhere.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
        // A resources folder with a space in its name, given as a file: URI.
        let dir = std::env::temp_dir().join(format!("cranepy fmu {}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("cranepy.json"), config_text("{test}")).unwrap();
        let uri = format!("file://{}", dir.display()).replace(' ', "%20");
        let uri = CString::new(uri).unwrap();
        let me = ffi::fmi2Instantiate(
            name.as_ptr(),
            0,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(me.is_null(), "model exchange is refused");
        let bad_guid = CString::new("{other}").unwrap();
        let c = ffi::fmi2Instantiate(
            name.as_ptr(),
            1,
            bad_guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null(), "another FMU's guid is refused");
        let c: *mut c_void = ffi::fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(ffi::fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 4.0), 0);
        assert_eq!(ffi::fmi2EnterInitializationMode(c), 0);
        assert_eq!(ffi::fmi2ExitInitializationMode(c), 0);
        assert_eq!(ffi::fmi2DoStep(c, 0.0, 0.1, 1), 0);
        let mut state = std::ptr::null_mut();
        assert_eq!(ffi::fmi2GetFMUstate(c, &mut state), 0);
        let mut size = 0;
        assert_eq!(ffi::fmi2SerializedFMUstateSize(c, state, &mut size), 0);
        let mut bytes = vec![0i8; size];
        assert_eq!(
            ffi::fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr().cast(), size),
            0
        );
        assert_eq!(
            ffi::fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr().cast(), size - 1),
            3
        );
        let mut back = std::ptr::null_mut();
        assert_eq!(
            ffi::fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), size, &mut back),
            0
        );
        assert_eq!(ffi::fmi2SetFMUstate(c, back), 0);
        assert_eq!(ffi::fmi2FreeFMUstate(c, &mut back), 0);
        assert!(back.is_null());
        assert_eq!(ffi::fmi2FreeFMUstate(c, &mut state), 0);
        let (vr, mut v) = ([1u32], [0.0f64]);
        assert_eq!(ffi::fmi2GetReal(c, vr.as_ptr(), 1, v.as_mut_ptr()), 0);
        assert!(v[0].is_finite());
        assert_eq!(ffi::fmi2GetReal(c, vr.as_ptr(), 1, std::ptr::null_mut()), 3);
        assert_eq!(
            ffi::fmi2GetInteger(c, vr.as_ptr(), 1, std::ptr::null_mut()),
            3
        );
        assert_eq!(
            ffi::fmi2GetInteger(c, vr.as_ptr(), 0, std::ptr::null_mut()),
            0
        );
        assert_eq!(ffi::fmi2CancelStep(c), 3);
        let mut last = 0.0;
        assert_eq!(ffi::fmi2GetRealStatus(c, 2, &mut last), 0);
        assert_eq!(last, 0.1);
        assert_eq!(ffi::fmi2Terminate(c), 0);
        ffi::fmi2FreeInstance(c);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
