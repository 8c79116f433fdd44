//! The C interface's contract, from Rust: no crash on NULL, NaN or an uninitialized
//! controller; the same numbers as the core; the checked-in header is the generated one.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use super::*;
use core::ptr::{null, null_mut};

fn params() -> OcCraneParams {
    let mut p = OcCraneParams {
        trolley_mass: 0.0,
        payload_mass: 0.0,
        height: 0.0,
        gravity: 0.0,
    };
    assert_eq!(oc_crane_params_default(&mut p), OcStatus::Ok);
    p
}

fn fig5_move() -> OcMove {
    let mut m = OcMove {
        start: [0.0, 0.0, 10.0],
        target: [5.0, 10.0, 8.0],
        duration: 15.0,
        start_time: 0.0,
        impulses: 3,
        amplitudes: [0.0; 16],
        times: [0.0; 16],
        shaped: [1; 3],
    };
    m.amplitudes[..3].copy_from_slice(&[0.25, 0.5, 0.25]);
    m.times[..3].copy_from_slice(&[0.0, 3.0, 6.0]);
    m
}

/// Gains to be filled in by one of the `oc_smc_gains_*` functions.
fn unset_gains() -> OcSmcGains {
    OcSmcGains {
        lambda: [0.0; 3],
        k1: 0.0,
        k2: 0.0,
        switching_gain: [0.0; 3],
        boundary_layer: 0.0,
    }
}

fn smc() -> OcController {
    let mut g = unset_gains();
    assert_eq!(oc_smc_gains_paper(&mut g), OcStatus::Ok);
    let mut c = OcController {
        words: [0; OC_CONTROLLER_WORDS],
    };
    assert_eq!(
        oc_controller_init_smc(&mut c, &g, &params(), &fig5_move(), 1e-3),
        OcStatus::Ok
    );
    c
}

fn at_rest(time: f64) -> OcSensors {
    OcSensors {
        time,
        position: [0.0, 0.0, 10.0],
        velocity: [0.0; 3],
        sway: [0.0; 2],
        sway_rate: [0.0; 2],
        has_ship: 0,
        ship: OcShipMotion::default(),
    }
}

#[test]
fn null_pointers_are_refused_everywhere() {
    let mut c = smc();
    let mut out = OcCommand::default();
    let s = at_rest(0.0);
    assert_eq!(oc_crane_params_default(null_mut()), OcStatus::NullPointer);
    assert_eq!(oc_smc_gains_paper(null_mut()), OcStatus::NullPointer);
    assert_eq!(oc_smc_gains_sea_state_4(null_mut()), OcStatus::NullPointer);
    assert_eq!(oc_asmc_gains_paper(null_mut()), OcStatus::NullPointer);
    assert_eq!(oc_pd_gains_stable(null_mut()), OcStatus::NullPointer);
    assert_eq!(
        oc_controller_update(null_mut(), &s, &mut out),
        OcStatus::NullPointer
    );
    assert_eq!(
        oc_controller_update(&mut c, null(), &mut out),
        OcStatus::NullPointer
    );
    assert_eq!(
        oc_controller_update(&mut c, &s, null_mut()),
        OcStatus::NullPointer
    );
    assert_eq!(oc_controller_reset(null_mut()), OcStatus::NullPointer);
    assert_eq!(oc_controller_set_move(&mut c, null()), OcStatus::NullPointer);
    assert_eq!(
        oc_controller_last_error(&mut c, null_mut(), 10),
        OcStatus::NullPointer
    );
    let g = OcPdGains {
        kp: [1.0; 3],
        kd: [1.0; 3],
        ku1: 0.0,
        ku2: 0.0,
    };
    assert_eq!(
        oc_controller_init_pd(null_mut(), &g, &fig5_move(), 1e-3),
        OcStatus::NullPointer
    );
    assert_eq!(
        oc_controller_init_pd(&mut c, null(), &fig5_move(), 1e-3),
        OcStatus::NullPointer
    );
    let mut state = OcState {
        q: [0.0, 0.0, 10.0, 0.0, 0.0],
        qd: [0.0; 5],
    };
    let u = [0.0, 0.0, -196200.0];
    assert_eq!(
        oc_plant_step(null(), &mut state, u.as_ptr(), null(), null(), 1e-3),
        OcStatus::NullPointer
    );
    assert_eq!(
        oc_plant_step(&params(), null_mut(), u.as_ptr(), null(), null(), 1e-3),
        OcStatus::NullPointer
    );
    assert_eq!(
        oc_plant_step(&params(), &mut state, null(), null(), null(), 1e-3),
        OcStatus::NullPointer
    );
}

#[test]
fn an_uninitialized_controller_is_refused() {
    let mut zeroed = OcController {
        words: [0; OC_CONTROLLER_WORDS],
    };
    let mut out = OcCommand::default();
    assert_eq!(
        oc_controller_update(&mut zeroed, &at_rest(0.0), &mut out),
        OcStatus::NotInitialized
    );
    assert_eq!(oc_controller_reset(&mut zeroed), OcStatus::NotInitialized);
    // A failed init leaves it uninitialized.
    let mut g = unset_gains();
    oc_smc_gains_paper(&mut g);
    g.boundary_layer = f64::NAN;
    assert_eq!(
        oc_controller_init_smc(&mut zeroed, &g, &params(), &fig5_move(), 1e-3),
        OcStatus::InvalidParameter
    );
    assert_eq!(
        oc_controller_update(&mut zeroed, &at_rest(0.0), &mut out),
        OcStatus::NotInitialized
    );
    let mut working = smc();
    let mut bad = OcSmcGains {
        lambda: [0.0; 3],
        k1: 0.0,
        k2: 0.0,
        switching_gain: [0.0; 3],
        boundary_layer: 0.0,
    };
    oc_smc_gains_paper(&mut bad);
    bad.k1 = f64::NAN;
    // A failed init leaves the storage uninitialized, not the old controller running.
    assert_eq!(
        oc_controller_init_smc(&mut working, &bad, &params(), &fig5_move(), 1e-3),
        OcStatus::InvalidParameter
    );
    assert_eq!(
        oc_controller_update(&mut working, &at_rest(0.0), &mut out),
        OcStatus::NotInitialized
    );
    let mut done = smc();
    assert_eq!(oc_controller_deinit(&mut done), OcStatus::Ok);
    assert_eq!(
        oc_controller_update(&mut done, &at_rest(0.0), &mut out),
        OcStatus::NotInitialized
    );
    assert_eq!(oc_controller_deinit(core::ptr::null_mut()), OcStatus::NullPointer);
    // Storage that is not 8-byte aligned is refused before it is read.
    let mut words = [0u64; OC_CONTROLLER_WORDS + 1];
    // SAFETY: 4 bytes into an array of more than OC_CONTROLLER_WORDS words.
    let misaligned = unsafe { words.as_mut_ptr().cast::<u8>().add(4) }.cast::<OcController>();
    assert_eq!(
        oc_controller_update(misaligned, &at_rest(0.0), &mut out),
        OcStatus::Misaligned
    );
}

#[test]
fn bad_values_give_their_status_and_a_message_and_change_nothing() {
    let mut c = smc();
    let mut out = OcCommand {
        force: [7.0; 3],
        ..OcCommand::default()
    };
    let mut s = at_rest(0.0);
    s.sway[1] = f64::NAN;
    assert_eq!(
        oc_controller_update(&mut c, &s, &mut out),
        OcStatus::NonFiniteInput
    );
    assert_eq!(out.force, [7.0; 3]); // not written
    let mut text = [0u8; 200];
    assert_eq!(
        oc_controller_last_error(&mut c, text.as_mut_ptr().cast(), text.len()),
        OcStatus::Ok
    );
    let end = text.iter().position(|&b| b == 0).unwrap();
    let message = core::str::from_utf8(&text[..end]).unwrap();
    assert!(
        message.contains("sensors.sway") && message.contains("NaN"),
        "{message}"
    );
    // A short buffer gets a cut, terminated message.
    let mut short = [0xffu8; 8];
    assert_eq!(
        oc_controller_last_error(&mut c, short.as_mut_ptr().cast(), short.len()),
        OcStatus::Ok
    );
    assert_eq!(short[7], 0);
    s = at_rest(0.0);
    s.position[2] = -1.0; // rope length below zero: singular
    assert_eq!(
        oc_controller_update(&mut c, &s, &mut out),
        OcStatus::SingularState
    );
    let mut bad = fig5_move();
    bad.impulses = 17;
    assert_eq!(oc_controller_set_move(&mut c, &bad), OcStatus::InvalidParameter);
    bad.impulses = 3;
    bad.amplitudes[0] = 0.5; // no longer summing to 1
    assert_eq!(oc_controller_set_move(&mut c, &bad), OcStatus::InvalidParameter);
    assert_eq!(
        oc_controller_update(&mut c, &at_rest(0.0), &mut out),
        OcStatus::Ok
    );
    let mut state = OcState {
        q: [0.0, 0.0, 10.0, 0.0, 0.0],
        qd: [0.0; 5],
    };
    let u = [f64::INFINITY, 0.0, 0.0];
    assert_eq!(
        oc_plant_step(&params(), &mut state, u.as_ptr(), null(), null(), 1e-3),
        OcStatus::NonFiniteInput
    );
    assert_eq!(
        oc_plant_step(&params(), &mut state, [0.0; 3].as_ptr(), null(), null(), -1.0),
        OcStatus::InvalidParameter
    );
    assert_eq!(state.q, [0.0, 0.0, 10.0, 0.0, 0.0]);
}

#[test]
fn the_sea_state_4_gains_are_the_cores_and_initialize_a_controller() {
    let mut g = unset_gains();
    assert_eq!(oc_smc_gains_sea_state_4(&mut g), OcStatus::Ok);
    let core = SlidingModeGains::SEA_STATE_4;
    assert_eq!(g.lambda, core.surface.lambda);
    assert_eq!(
        (g.k1, g.k2, g.boundary_layer),
        (core.surface.k1, core.surface.k2, core.boundary_layer)
    );
    assert_eq!(g.switching_gain, core.switching);
    let mut c = OcController {
        words: [0; OC_CONTROLLER_WORDS],
    };
    assert_eq!(
        oc_controller_init_smc(&mut c, &g, &params(), &fig5_move(), 1e-3),
        OcStatus::Ok
    );
}

#[test]
fn names_and_version_are_static_strings() {
    // SAFETY: both return pointers to static NUL-terminated strings.
    let text = |p: *const core::ffi::c_char| {
        unsafe { core::ffi::CStr::from_ptr(p) }
            .to_str()
            .unwrap()
            .to_owned()
    };
    assert_eq!(text(oc_status_name(1)), "OC_STATUS_NULL_POINTER");
    assert_eq!(text(oc_status_name(-7)), "unknown status");
    assert_eq!(text(oc_version()), env!("CARGO_PKG_VERSION"));
}

#[test]
fn the_ffi_loop_gives_the_cores_numbers_bit_for_bit() {
    // 25 s of TP-SMC (the move arrives at 21 s) through the C interface against the core.
    let mut c = smc();
    let plant = CraneParams::default();
    let law = Law::Smc(TrajectorySlidingMode::new(SlidingModeGains::PAPER, plant).unwrap());
    let mut core = CraneController::new(law, fig5_move().core().unwrap(), 1e-3).unwrap();
    let mut state = OcState {
        q: [0.0, 0.0, 10.0, 0.0, 0.0],
        qd: [0.0; 5],
    };
    let mut reference = State::new(state.q, state.qd);
    let still = StageInputs::still(&plant);
    for k in 0..25_000 {
        let mut s = at_rest(k as f64 * 1e-3);
        s.position = [state.q[0], state.q[1], state.q[2]];
        s.velocity = [state.qd[0], state.qd[1], state.qd[2]];
        s.sway = [state.q[3], state.q[4]];
        s.sway_rate = [state.qd[3], state.qd[4]];
        let mut out = OcCommand::default();
        assert_eq!(oc_controller_update(&mut c, &s, &mut out), OcStatus::Ok);
        let sensors = reading(&s);
        assert_eq!(core.update(&sensors).unwrap().force, out.force);
        assert_eq!(
            oc_plant_step(&params(), &mut state, out.force.as_ptr(), null(), null(), 1e-3),
            OcStatus::Ok
        );
        reference = advance(
            &plant,
            1e-3,
            &reference,
            &Vector3::from(out.force),
            [&still, &still, &still],
        )
        .unwrap();
        assert_eq!((reference.q_array(), reference.qd_array()), (state.q, state.qd));
    }
    // 4 s after arrival the load is within 2 and 4 cm of the target (the 0.05 m settling band).
    assert!(
        (state.q[0] - 5.0).abs() < 0.05 && (state.q[1] - 10.0).abs() < 0.05,
        "{:?}",
        state.q
    );
}

#[test]
fn the_checked_in_header_is_the_generated_one() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let path = std::path::Path::new(dir).join("include/offshore_crane.h");
    let config = cbindgen::Config::from_file(std::path::Path::new(dir).join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut generated);
    if std::env::var_os("UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let checked_in = std::fs::read(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "rust/ffi/include/offshore_crane.h is stale: regenerate it with `UPDATE_HEADER=1 cargo test --features std` in rust/ffi"
    );
}

#[test]
fn storage_that_forges_the_first_guard_word_is_refused() {
    // Random storage whose first word happens to be the magic: before the second guard word,
    // its garbage was read as a controller and last_error crashed.
    let mut forged = OcController {
        words: [0xffff_ffff_ffff_ffff; OC_CONTROLLER_WORDS],
    };
    forged.words[0] = MAGIC;
    let mut out = OcCommand::default();
    let mut text = [0u8; 64];
    assert_eq!(
        oc_controller_last_error(&mut forged, text.as_mut_ptr().cast(), text.len()),
        OcStatus::NotInitialized
    );
    assert_eq!(
        oc_controller_update(&mut forged, &at_rest(0.0), &mut out),
        OcStatus::NotInitialized
    );
    assert_eq!(oc_controller_reset(&mut forged), OcStatus::NotInitialized);
}

/// The core's reading of a C sample without ship motion.
fn reading(s: &OcSensors) -> SensorReading {
    SensorReading {
        time: s.time,
        position: s.position,
        velocity: s.velocity,
        sway: s.sway,
        sway_rate: s.sway_rate,
        ship: None,
    }
}

/// ASMC's paper gains, as a C caller gets them.
fn asmc_gains_paper() -> OcAsmcGains {
    let mut g = OcAsmcGains {
        lambda: [0.0; 3],
        k1: 0.0,
        k2: 0.0,
        gamma: [0.0; 3],
        band: 0.0,
        alpha: [0.0; 3],
        filter_time_constant: 0.0,
        relaxation_time: 0.0,
        initial_gain: [0.0; 3],
        boundary_layer: 0.0,
    };
    assert_eq!(oc_asmc_gains_paper(&mut g), OcStatus::Ok);
    g
}

fn asmc() -> OcController {
    let g = asmc_gains_paper();
    let mut c = OcController {
        words: [0; OC_CONTROLLER_WORDS],
    };
    assert_eq!(
        oc_controller_init_asmc(&mut c, &g, &params(), &fig5_move(), 1e-3),
        OcStatus::Ok
    );
    c
}

#[test]
fn a_finite_but_absurd_sample_is_a_status_and_changes_nothing() {
    for make in [smc as fn() -> OcController, asmc] {
        let mut c = make();
        let mut fresh = make();
        let mut absurd = at_rest(0.0);
        absurd.position[0] = 1e308;
        absurd.sway_rate = [3e307, -3e307];
        let mut out = OcCommand {
            force: [7.0; 3],
            ..OcCommand::default()
        };
        let status = oc_controller_update(&mut c, &absurd, &mut out);
        assert_eq!(status, OcStatus::NonFiniteResult);
        assert_eq!(out.force, [7.0; 3]); // not written
                                         // The controller goes on as if the sample had never come: the same numbers as a fresh one.
        let (mut a, mut b) = (OcCommand::default(), OcCommand::default());
        assert_eq!(oc_controller_update(&mut c, &at_rest(1e-3), &mut a), OcStatus::Ok);
        assert_eq!(
            oc_controller_update(&mut fresh, &at_rest(1e-3), &mut b),
            OcStatus::Ok
        );
        assert_eq!((a.force, a.sliding, a.gain), (b.force, b.sliding, b.gain));
        assert!(a.sliding.iter().chain(a.gain.iter()).all(|v| v.is_finite()));
    }
}

#[test]
fn a_surface_pole_beyond_the_control_period_is_refused_at_init() {
    // lambda T < 2 is the sampled surface's stability bound (SlidingSurface::check_period);
    // 1e308 was accepted before, and every update then failed.
    let period = 1e-3;
    for lambda in [1e308, 2.0 / period, f64::INFINITY] {
        let mut g = unset_gains();
        oc_smc_gains_paper(&mut g);
        g.lambda[0] = lambda;
        let mut c = OcController {
            words: [0; OC_CONTROLLER_WORDS],
        };
        assert_eq!(
            oc_controller_init_smc(&mut c, &g, &params(), &fig5_move(), period),
            OcStatus::InvalidParameter,
            "lambda = {lambda}"
        );
        let mut a = asmc_gains_paper();
        a.lambda[2] = lambda;
        assert_eq!(
            oc_controller_init_asmc(&mut c, &a, &params(), &fig5_move(), period),
            OcStatus::InvalidParameter,
            "lambda = {lambda}"
        );
    }
    // Just inside the bound initializes.
    let mut g = unset_gains();
    oc_smc_gains_paper(&mut g);
    g.lambda[1] = 1.99 / period;
    let mut c = OcController {
        words: [0; OC_CONTROLLER_WORDS],
    };
    assert_eq!(
        oc_controller_init_smc(&mut c, &g, &params(), &fig5_move(), period),
        OcStatus::Ok
    );
}

/// A NUL-terminated name for the generic entry points.
fn c_name(s: &str) -> Vec<c_char> {
    s.bytes().map(|b| b as c_char).chain([0]).collect()
}

#[test]
fn every_law_of_the_table_initializes_from_its_preset_and_runs_as_the_core() {
    let model = params();
    for kind in LawKind::ALL {
        let k = c_name(kind.name());
        let mut count = 0u32;
        assert_eq!(oc_law_value_count(k.as_ptr(), &mut count), OcStatus::Ok);
        assert_eq!(count as usize, kind.value_count());
        assert!(count <= OC_LAW_MAX_VALUES);
        let preset = kind.presets()[0];
        let mut values = [0.0; MAX_VALUES];
        let p = c_name(preset);
        assert_eq!(
            oc_law_preset_values(
                k.as_ptr(),
                p.as_ptr(),
                values.as_mut_ptr(),
                MAX_VALUES as u32,
                &mut count
            ),
            OcStatus::Ok
        );
        let mut c = OcController {
            words: [0; OC_CONTROLLER_WORDS],
        };
        assert_eq!(
            oc_controller_init_law(
                &mut c,
                k.as_ptr(),
                values.as_ptr(),
                count,
                &model,
                &fig5_move(),
                1e-3
            ),
            OcStatus::Ok,
            "{}",
            kind.name()
        );
        let law = Law::preset(kind, preset, CraneParams::default())
            .unwrap()
            .unwrap();
        let mut core = CraneController::new(law, fig5_move().core().unwrap(), 1e-3).unwrap();
        for step in 0..50 {
            let mut s = at_rest(step as f64 * 1e-3);
            s.sway = [0.01, -0.02];
            let mut out = OcCommand::default();
            assert_eq!(oc_controller_update(&mut c, &s, &mut out), OcStatus::Ok);
            let expected = core.update(&reading(&s)).unwrap();
            assert_eq!(
                (out.force, out.sliding, out.gain),
                (expected.force, expected.sliding, expected.gain),
                "{} at sample {step}",
                kind.name()
            );
        }
    }
}

#[test]
fn the_generic_entry_points_refuse_bad_names_counts_and_pointers() {
    let (lqi, bryson) = (c_name("lqi"), c_name("bryson"));
    let mut count = 0u32;
    let mut values = [0.0; MAX_VALUES];
    let mut c = OcController {
        words: [0; OC_CONTROLLER_WORDS],
    };
    // Unknown, NULL and unterminated names.
    assert_eq!(
        oc_law_value_count(c_name("pid").as_ptr(), &mut count),
        OcStatus::InvalidParameter
    );
    assert_eq!(oc_law_value_count(null(), &mut count), OcStatus::NullPointer);
    let long = [b'a' as c_char; 64];
    assert_eq!(
        oc_law_value_count(long.as_ptr(), &mut count),
        OcStatus::InvalidParameter
    );
    // 32 bytes and no NUL: refused without reading past them; 31 bytes and a NUL are read as a
    // name (an unknown one here).
    let full = [b'a' as c_char; 32];
    assert_eq!(
        oc_law_value_count(full.as_ptr(), &mut count),
        OcStatus::InvalidParameter
    );
    let mut longest = [b'a' as c_char; 32];
    longest[31] = 0;
    assert_eq!(
        oc_law_value_count(longest.as_ptr(), &mut count),
        OcStatus::InvalidParameter
    );
    // A size query: no buffer, the count told.
    count = 0;
    assert_eq!(
        oc_law_preset_values(lqi.as_ptr(), bryson.as_ptr(), null_mut(), 0, &mut count),
        OcStatus::BadLength
    );
    assert_eq!(count, 12);
    assert_eq!(
        oc_law_preset_values(lqi.as_ptr(), bryson.as_ptr(), null_mut(), 12, &mut count),
        OcStatus::NullPointer
    );
    assert_eq!(
        oc_law_value_count(lqi.as_ptr(), null_mut()),
        OcStatus::NullPointer
    );
    assert_eq!(
        oc_law_preset_values(
            lqi.as_ptr(),
            c_name("paper").as_ptr(),
            values.as_mut_ptr(),
            18,
            &mut count
        ),
        OcStatus::InvalidParameter
    );
    // Too small a buffer: the count is told, nothing written.
    assert_eq!(
        oc_law_preset_values(lqi.as_ptr(), bryson.as_ptr(), values.as_mut_ptr(), 3, &mut count),
        OcStatus::BadLength
    );
    assert_eq!((count, values[0]), (12, 0.0));
    assert_eq!(
        oc_law_preset_values(lqi.as_ptr(), bryson.as_ptr(), values.as_mut_ptr(), 18, &mut count),
        OcStatus::Ok
    );
    // A wrong count, NULL values, a NULL model for a law that has one, and a bad weight.
    let model = params();
    let init = |c: &mut OcController, values: *const f64, count: u32, model: *const OcCraneParams| {
        oc_controller_init_law(c, lqi.as_ptr(), values, count, model, &fig5_move(), 1e-3)
    };
    assert_eq!(init(&mut c, values.as_ptr(), 11, &model), OcStatus::BadLength);
    assert_eq!(init(&mut c, null(), 12, &model), OcStatus::NullPointer);
    assert_eq!(init(&mut c, values.as_ptr(), 12, null()), OcStatus::NullPointer);
    values[3] = 0.0; // sway_weight must be > 0
    assert_eq!(
        init(&mut c, values.as_ptr(), 12, &model),
        OcStatus::InvalidParameter
    );
    let mut text = [0 as c_char; 128];
    let mut out = OcCommand::default();
    assert_eq!(
        oc_controller_update(&mut c, &at_rest(0.0), &mut out),
        OcStatus::NotInitialized
    );
    let _ = &mut text;
    // TP-PD takes no model, so NULL is allowed there.
    let (pd, stable) = (c_name("tp-pd"), c_name("stable"));
    assert_eq!(
        oc_law_preset_values(pd.as_ptr(), stable.as_ptr(), values.as_mut_ptr(), 18, &mut count),
        OcStatus::Ok
    );
    assert_eq!(
        oc_controller_init_law(
            &mut c,
            pd.as_ptr(),
            values.as_ptr(),
            count,
            null(),
            &fig5_move(),
            1e-3
        ),
        OcStatus::Ok
    );
    assert_eq!(
        oc_controller_update(&mut c, &at_rest(0.0), &mut out),
        OcStatus::Ok
    );
}
