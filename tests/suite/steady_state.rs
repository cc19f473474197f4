//! Steady state under harmonic input: the exact identities of NOTES.md, the linearised model's
//! closed form, and sweep determinism.

use jounce::integrators::Method;
use jounce::model::QuarterCarParams;
use jounce::paper::{
    Quantity, SteadyStateOptions, SweepOptions, eq15_slope, linear_response, steady_state, sweep,
};
use jounce::study::sweep::frequency_grid;

#[test]
fn mean_force_identities_hold_exactly() {
    // With one compression and one rebound stroke per period, the mean damper force is
    // (c+ - c-)(y2_max - y2_min)/T and the mean tyre force k1 mean(y1); both vanish, so
    // mean(y1) = 0 and mean(y2)/half_p2p(y2) = -2 (c+ - c-) f / k2 exactly.
    let p = QuarterCarParams::paper();
    for f in [0.7, 1.0, 2.0, 3.5, 5.0, 8.0, 12.0, 20.0] {
        let ss = steady_state(&p, f, &SteadyStateOptions::default()).unwrap();
        assert_eq!(ss.switches_per_period, 2, "{f} Hz");
        let y1 = ss.get(Quantity::Y1);
        let y2 = ss.get(Quantity::Y2);
        let ratio = y2.mean / y2.amp;
        let predicted = eq15_slope(&p) * f;
        println!(
            "{f} Hz: {} periods, residual {:e}; mean(y1) = {:e}; mean(y2)/amp(y2) = {ratio:.12} vs {predicted:.12}",
            ss.periods, ss.residual, y1.mean
        );
        assert!(
            y1.mean.abs() < 1e-9 * y1.amp,
            "{f} Hz: mean(y1) = {:e}",
            y1.mean
        );
        assert!(
            (ratio - predicted).abs() < 1e-9 * predicted.abs(),
            "{f} Hz: {ratio} vs {predicted}"
        );
        // Fig. 10: the sprung mass's mean shift is the suspension's mean compression.
        let x2 = ss.get(Quantity::X2);
        assert!((x2.mean - y2.mean).abs() < 1e-9 * y2.amp);
        // The general form, valid for any number of strokes: mean(y2) = -(c+ - c-) S f / k2.
        let general = -(p.c2_rebound - p.c2_compression) * ss.rebound_travel * f / p.k2;
        assert!((y2.mean - general).abs() < 1e-9 * y2.amp);
    }
}

#[test]
fn rk45_steady_state_agrees_with_exact() {
    let p = QuarterCarParams::paper();
    let exact = steady_state(&p, 3.0, &SteadyStateOptions::default()).unwrap();
    let rk = steady_state(
        &p,
        3.0,
        &SteadyStateOptions {
            method: Method::Rk45 {
                rtol: 1e-11,
                atol: 1e-13,
            },
            ..Default::default()
        },
    )
    .unwrap();
    for q in Quantity::ALL {
        let (a, b) = (exact.get(q), rk.get(q));
        let scale = a.amp.max(1e-3);
        assert!((a.mean - b.mean).abs() < 1e-8 * scale, "{q:?} mean");
        assert!((a.rms - b.rms).abs() < 1e-8 * scale, "{q:?} rms");
        assert!((a.amp - b.amp).abs() < 1e-8 * scale, "{q:?} amp");
    }
}

#[test]
fn symmetric_damper_equals_linear_closed_form() {
    // With c+ = c- = c_eq the non-linear run *is* the linearised model: its time-domain steady
    // state must equal the frequency-response closed form, with no mean shift.
    let p = QuarterCarParams::paper();
    let sym = p.linearised();
    for f in [0.8, 2.0, 11.0] {
        let ss = steady_state(&sym, f, &SteadyStateOptions::default()).unwrap();
        let lin = linear_response(&p, f);
        for q in Quantity::ALL {
            let s = ss.get(q);
            let amp = lin.amplitude(q);
            assert!(
                s.mean.abs() < 1e-10 * amp,
                "{f} Hz {q:?}: mean {:e}",
                s.mean
            );
            assert!(
                (s.amp - amp).abs() < 1e-10 * amp,
                "{f} Hz {q:?}: {} vs {amp}",
                s.amp
            );
            assert!(
                (s.rms - amp / 2f64.sqrt()).abs() < 1e-10 * amp,
                "{f} Hz {q:?} rms"
            );
            // First harmonic: Re(X e^{iwt}) = Re X cos - Im X sin.
            let x = lin.quantity_phasor(q);
            let (a1, b1) = s.harmonics[0];
            assert!(
                (a1 - x.re).abs() < 1e-10 * amp && (b1 + x.im).abs() < 1e-10 * amp,
                "{q:?}"
            );
            assert!(s.harmonics[1].0.abs() < 1e-10 * amp);
        }
    }
}

#[test]
fn non_convergence_is_an_error() {
    let p = QuarterCarParams::paper();
    let opts = SteadyStateOptions {
        max_periods: 1,
        informed_start: false,
        ..Default::default()
    };
    let err = steady_state(&p, 2.0, &opts).unwrap_err();
    assert!(
        matches!(
            err,
            jounce::Error::SteadyStateNotConverged { periods: 1, .. }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains("steady state not reached"),
        "{err}"
    );
}

#[test]
fn sweep_is_identical_whatever_the_thread_count() {
    let p = QuarterCarParams::paper();
    let freqs = frequency_grid(0.5, 20.0, 12).unwrap();
    assert_eq!((freqs[0], freqs[11]), (0.5, 20.0));
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sweep(&p, &freqs, &SweepOptions::default(), &|| {}).unwrap())
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two);
    assert!(one.windows(2).all(|w| w[0].freq_hz < w[1].freq_hz));
    assert!(frequency_grid(5.0, 1.0, 10).is_err());
    assert!(frequency_grid(1.0, 5.0, 1).is_err());
}

/// `steady`'s harmonics (`jounce::study::steady`) on the hopping quarter car, whose orbit has
/// every harmonic (stops, a wheel in the air): each is the discrete Fourier transform of the
/// last period of a plain run from rest 300 periods long (an independent route: the step loop,
/// a grid of 512 samples a period), amplitude and phase as one complex number; every phase is
/// given. The road's own higher harmonics and the forces of a stop that never engages (a
/// smaller amplitude) are rounding or zero: their phases are NaN, not numbers set by rounding.
#[test]
fn harmonic_phases_are_given_where_the_orbit_sets_them_and_nan_where_rounding_would() {
    use jounce::model::vehicle::{HarmonicRoad, presets};
    use jounce::study::ModelSource;
    use jounce::study::simulate::{SimulateRequest, simulate};
    use jounce::study::steady::{HARMONICS, steady};
    let spec = presets::quarter_car_stops();
    let (f, a) = (1.5, 0.04);
    let road = HarmonicRoad {
        amplitude: a,
        freq_hz: f,
    };
    let st = steady(&spec, road, Method::Exact).unwrap();
    let period = 1.0 / f;
    let n = 512;
    let run = simulate(
        &ModelSource::from(spec.clone()),
        &SimulateRequest {
            freq_hz: f,
            t_end: 300.0 * period,
            dt: Some(period / n as f64),
            max_steps: None,
            max_rows: 1_000_000,
            amplitude: Some(a),
            event_rows: false,
            method: Method::Exact,
        },
    )
    .unwrap();
    let width = run.columns.len();
    let first = run.t.len() - 1 - n; // the rows of [299 T, 300 T)
    assert!(
        (run.t[first] - 299.0 * period).abs() < 1e-9,
        "{}",
        run.t[first]
    );
    for name in ["body.z", "wheel.z", "body.vz", "wheel.vz"] {
        let c = run.columns.iter().position(|x| x == name).unwrap();
        let s = st.names.iter().position(|x| x == name).unwrap();
        let x: Vec<f64> = (first..first + n)
            .map(|i| run.values[i * width + c])
            .collect();
        let largest = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 1..=HARMONICS {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in x.iter().enumerate() {
                let arg = -2.0 * std::f64::consts::PI * (k * i) as f64 / n as f64;
                re += v * arg.cos();
                im += v * arg.sin();
            }
            let want = nalgebra::Complex::new(2.0 * re / n as f64, 2.0 * im / n as f64);
            let (amp, phase) = (st.harmonics[s][2 * k - 2], st.harmonics[s][2 * k - 1]);
            assert!(phase.is_finite(), "{name} h{k}: amplitude {amp}, no phase");
            let got = nalgebra::Complex::from_polar(amp, phase.to_radians());
            assert!(
                (got - want).norm() < 1e-6 * largest,
                "{name} h{k}: steady {got} vs the run's {want}"
            );
            // (the orbit's own harmonics, far above the floor)
            assert!(amp > 1e-3 * largest, "{name} h{k}: {amp}");
        }
    }
    let r = st.names.iter().position(|x| x == "road.road").unwrap();
    assert!(
        (st.harmonics[r][0] - a).abs() < 1e-14,
        "{}",
        st.harmonics[r][0]
    );
    assert!(
        (st.harmonics[r][1] + 90.0).abs() < 1e-9,
        "{}",
        st.harmonics[r][1]
    );
    for k in 2..=HARMONICS {
        assert!(st.harmonics[r][2 * k - 2] < 1e-15 * a);
        assert!(st.harmonics[r][2 * k - 1].is_nan(), "road h{k}");
    }
    // At 5 mm nothing reaches the bump stop: its force is zero all period, with no phase.
    let small = steady(
        &spec,
        HarmonicRoad {
            amplitude: 0.005,
            ..road
        },
        Method::Exact,
    )
    .unwrap();
    let b = small
        .names
        .iter()
        .position(|x| x == "bump_stop.force")
        .unwrap();
    assert_eq!(small.stats[b][3..], [0.0, 0.0], "the stop engages");
    for k in 1..=HARMONICS {
        assert_eq!(small.harmonics[b][2 * k - 2], 0.0);
        assert!(small.harmonics[b][2 * k - 1].is_nan(), "bump stop h{k}");
    }
}
