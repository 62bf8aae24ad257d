//! Commanded drives (docs/model.md §11) and the stepping simulator: a servo that steps its command
//! at a trapezoid's corners is that trapezoid, bit for bit; a run advanced in many small calls
//! is the run advanced at once; commands given while stepping are the commands of a table.

use std::borrow::Cow;

use cranepy::drive::{Input, Profile, Servo};
use cranepy::model::{Chain, CraneSpec};
use cranepy::simulate::{servo_drives, simulate, Control, DriveRef, Output, Settings, Stepper};

mod common;
use common::{assert_same_table, col, paper_crane};

/// The paper's crane with servos for the slew and the rotator, commanded at `times`.
fn servo_crane(slew: (&[f64], &[f64]), rotation: (&[f64], &[f64]), lag: f64) -> Chain {
    let mut spec = CraneSpec::paper(true);
    spec.slew = Input::Rate {
        initial: 0.0,
        rate: Profile::Servo(Servo::new("slew", 0.25, lag, None, 0.0, slew.0, slew.1).unwrap()),
    };
    spec.rotation = Input::Rate {
        initial: 0.0,
        rate: Profile::Servo(
            Servo::new("rotation", 1.0, lag, None, 0.0, rotation.0, rotation.1).unwrap(),
        ),
    };
    Chain::crane(spec).unwrap()
}

/// Two runs bit for bit: their tables, their events and their breakpoints.
fn assert_same(a: &Output, b: &Output) {
    assert_same_table(a, b);
    assert_eq!(a.events, b.events);
    assert_eq!(a.breakpoints, b.breakpoints);
}

fn never(_: f64) -> Control {
    Control::Continue
}

#[test]
fn servo_steps_are_the_paper_trapezoids() {
    let paper = simulate(
        &paper_crane(true),
        &[0.0; 2],
        &[0.0; 2],
        &Settings::default(),
    )
    .unwrap();
    // Slew 0 → 0.25 rad/s at 3 s, back at 6 s, a_max = 0.25/1 s; rotator 0 → 0.5 at 7 s, back
    // at 9.5 s, a_max = 0.5/0.5 s.
    let chain = servo_crane((&[3.0, 6.0], &[0.25, 0.0]), (&[7.0, 9.5], &[0.5, 0.0]), 0.0);
    let servo = simulate(&chain, &[0.0; 2], &[0.0; 2], &Settings::default()).unwrap();
    assert_same(&servo, &paper);
    assert_eq!(servo.events.len(), 88);
    assert_eq!(servo.stats, paper.stats);
}

#[test]
fn many_small_advances_are_one_run() {
    let chain = paper_crane(true);
    let settings = Settings::default();
    let once = simulate(&chain, &[0.0; 2], &[0.0; 2], &settings).unwrap();
    let mut run = Stepper::new(Cow::Borrowed(&chain), &[0.0; 2], &[0.0; 2], &settings).unwrap();
    let t_col = col(&once, "t").to_vec();
    let theta2 = col(&once, "theta2").to_vec();
    let idx = run
        .columns()
        .index(cranepy::output::Quantity::Angle(1))
        .unwrap();
    for k in 1..=30_000 {
        let t = k as f64 * 1e-3;
        run.advance(t.min(settings.t_end), &mut never).unwrap();
        assert_eq!(run.now(), t);
        assert_eq!(run.state()[0], t);
        if k % 10 == 0 {
            // The state at a row's time is that row, to the integration tolerance (the state
            // comes from a step landing there, the row from the step across it).
            let row = k / 10;
            assert!((t_col[row] - t).abs() < 1e-12);
            assert!(
                (theta2[row] - run.state()[idx]).abs() < 1e-9,
                "theta2 at {t}"
            );
        }
    }
    assert_same(&run.finish().unwrap(), &once);
}

#[test]
fn commands_while_stepping_are_a_servo_table() {
    // A controller's commands every 10 ms: a trapezoid-like operator command with a feedback
    // correction that changes at every instant while the load swings.
    let period = 0.01;
    let run_chain = servo_crane((&[], &[]), (&[], &[]), 0.05);
    let settings = Settings {
        t_end: 12.0,
        ..Settings::default()
    };
    let drives = servo_drives(&run_chain);
    assert_eq!(
        drives,
        vec![
            ("slew".to_string(), DriveRef::Slew),
            ("Q".to_string(), DriveRef::Joint(2))
        ]
    );
    let mut run = Stepper::new(Cow::Owned(run_chain), &[0.0; 2], &[0.0; 2], &settings).unwrap();
    let dtheta1 = run
        .columns()
        .index(cranepy::output::Quantity::Rate(0))
        .unwrap();
    let (mut times, mut slew, mut rot) = (vec![], vec![], vec![]);
    let n = (settings.t_end / period).round() as usize;
    for k in 0..n {
        let t = k as f64 * period;
        run.advance(t, &mut never).unwrap();
        let operator = if (1.0..4.0).contains(&t) { 0.25 } else { 0.0 };
        let u = operator - 0.5 * run.state()[dtheta1];
        let r = if (5.0..6.0).contains(&t) { 0.5 } else { 0.0 };
        run.command(DriveRef::Slew, "slew", u).unwrap();
        run.command(DriveRef::Joint(2), "rotation", r).unwrap();
        times.push(t);
        slew.push(u);
        rot.push(r);
    }
    run.advance(settings.t_end, &mut never).unwrap();
    let stepped = run.finish().unwrap();
    let table = servo_crane((&times, &slew), (&times, &rot), 0.05);
    let open = simulate(&table, &[0.0; 2], &[0.0; 2], &settings).unwrap();
    assert_same(&stepped, &open);
    assert!(stepped.events.len() > 4, "{:?}", stepped.events.len());
}
