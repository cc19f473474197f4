//! Frequency responses to the road (`study::frf`): the quarter car against its closed-form
//! transfer functions, the half car (rear wheel delayed) against the first harmonic of its
//! periodic steady state in the time domain, the equivalent damping against Eq. 13, and
//! the response PSD against its definition.

use jounce::analysis::frf::equivalent_damping;
use jounce::integrators::Method;
use jounce::model::vehicle::{HarmonicRoad, presets};
use jounce::nalgebra::Complex;
use jounce::study::ModelSource;
use jounce::study::frf::{FrfRequest, frf};

type C = Complex<f64>;

fn request(outputs: &[&str], regime: &str) -> FrfRequest {
    FrfRequest {
        outputs: outputs.iter().map(|s| s.to_string()).collect(),
        f_min: 0.1,
        f_max: 50.0,
        points: 200,
        regime: regime.into(),
        ..FrfRequest::default()
    }
}

fn close(got: C, want: C, tol: f64, what: &str) {
    let d = (got - want).norm() / want.norm();
    assert!(d < tol, "{what}: {got} vs {want} (relative {d:e})");
}

/// The paper's quarter car (wheel m1 on a tyre k1, c1; body m2 on a spring k2 and the
/// damper c2) in each damper regime and at its equivalent damping: with `s = i w` and
/// `D = (m1 s^2 + (c1 + c2) s + k1 + k2)(m2 s^2 + c2 s + k2) - (c2 s + k2)^2`,
/// body / road `= (k1 + c1 s)(k2 + c2 s) / D`, wheel / road `= (k1 + c1 s)(m2 s^2 + c2 s + k2) / D`;
/// the damper's travel is body - wheel, its force `c2 s` times that, the tyre's force
/// `(k1 + c1 s)(wheel - road)`, the body's acceleration `s^2` body. At 200 frequencies,
/// 1e-9 relative.
#[test]
fn a_quarter_cars_response_is_its_closed_form_transfer_function() {
    let model = ModelSource::preset("paper").unwrap();
    let spec = &model.spec;
    let el = |n: &str| spec.elements.iter().find(|e| e.name == n).unwrap().clone();
    let mass = |n: &str| spec.bodies.iter().find(|b| b.name == n).unwrap().mass;
    let (m1, m2) = (mass("wheel"), mass("body"));
    let (k1, c1) = (el("tyre").stiffness.unwrap(), el("tyre").damping.unwrap());
    let k2 = el("spring").stiffness.unwrap();
    let slopes = el("damper").slopes.unwrap();
    let outputs = [
        "body.z",
        "wheel.z",
        "damper.travel",
        "damper.force",
        "tyre.force",
        "body.z.acc",
        "body.vz",
    ];
    // compression is the shortening damper (negative extension rate): the first slope
    for (regime, c2) in [
        ("damper=compression", slopes[0]),
        ("damper=rebound", slopes[1]),
        ("equivalent", 0.5 * (slopes[0] + slopes[1])),
    ] {
        let mut r = request(&outputs, regime);
        if regime == "equivalent" {
            r.amplitude = Some(0.02);
        }
        let rep = frf(&model, &r).unwrap();
        assert_eq!(rep.freqs.len(), 200);
        assert_eq!((rep.freqs[0], rep.freqs[199]), (0.1, 50.0));
        for (k, &f) in rep.freqs.iter().enumerate() {
            let s = C::new(0.0, 2.0 * std::f64::consts::PI * f);
            let d = (s * s * m1 + s * (c1 + c2) + k1 + k2) * (s * s * m2 + s * c2 + k2)
                - (s * c2 + k2) * (s * c2 + k2);
            let body = (s * c1 + k1) * (s * c2 + k2) / d;
            let wheel = (s * c1 + k1) * (s * s * m2 + s * c2 + k2) / d;
            let want = [
                body,
                wheel,
                body - wheel,
                s * c2 * (body - wheel),
                (s * c1 + k1) * (wheel - 1.0),
                s * s * body,
                s * body,
            ];
            for ((name, h), w) in outputs.iter().zip(&rep.response[k]).zip(want) {
                close(*h, w, 1e-9, &format!("{regime} {name} at {f} Hz"));
            }
        }
        // the table: magnitude and phase in (-180, 180]
        let rows = rep.rows();
        let h = rep.response[17][0];
        assert_eq!(rows[17][1], h.norm());
        assert!((rows[17][2] - h.arg().to_degrees()).abs() < 1e-12);
        assert!(rows.iter().all(|r| r[2] > -180.0 && r[2] <= 180.0));
    }
}

/// The half car (front and rear dampers made linear, so that the steady state is the linear
/// response; the rear wheel meets the road a wheelbase later at the model's speed): the
/// frequency response times the amplitude is the first harmonic of the periodic steady state
/// the exact integrator finds in the time domain, for every state and element force, and the
/// higher harmonics vanish. Independent routes: an LU solve of `(i w I - A) X = B` against
/// a simulated orbit and a DFT of it.
#[test]
fn a_half_cars_response_is_the_first_harmonic_of_its_steady_state() {
    let mut spec = presets::half_car();
    for e in &mut spec.elements {
        if let Some(s) = e.slopes.take() {
            e.breakpoints = None;
            e.damping = Some(s.iter().sum::<f64>() / s.len() as f64);
        }
    }
    let model = ModelSource::from(spec.clone());
    let a = 0.01;
    for f in [0.7, 1.3, 3.1, 8.0, 12.5] {
        let st = jounce::study::steady::steady(
            &spec,
            HarmonicRoad {
                amplitude: a,
                freq_hz: f,
            },
            Method::Exact,
        )
        .unwrap();
        let names: Vec<&str> = st
            .names
            .iter()
            .map(String::as_str)
            .filter(|n| !n.starts_with("road.") && !n.ends_with(".acc"))
            .collect();
        let mut r = request(&names, "nominal");
        (r.f_min, r.f_max, r.points) = (f, 2.0 * f, 2);
        let rep = frf(&model, &r).unwrap();
        assert!(rep.input.contains("20 m/s"), "{}", rep.input);
        for (name, h) in names.iter().zip(&rep.response[0]) {
            let i = st.names.iter().position(|n| n == name).unwrap();
            let (amp, phase) = (st.harmonics[i][0], st.harmonics[i][1]);
            // the road is a sin(w t) = Re(-i a e^{i w t})
            let want = *h * C::new(0.0, -a);
            let got = C::from_polar(amp, phase.to_radians());
            let scale = want.norm().max(1e-12 * a);
            assert!(
                (got - want).norm() < 1e-8 * scale,
                "{name} at {f} Hz: steady {got} vs frf {want}"
            );
            assert!(st.harmonics[i][2] < 1e-9 * scale.max(amp), "{name}: h2");
            // The first harmonic's phase is given; those of the vanishing ones are not (NaN):
            // rounding sets them.
            assert!(phase.is_finite(), "{name}: h1 phase");
            for k in 2..=jounce::study::steady::HARMONICS {
                let p = st.harmonics[i][2 * k - 1];
                assert!(p.is_nan(), "{name} at {f} Hz: h{k} phase {p}");
            }
        }
    }
}

/// A multi-slope damper's equivalent damping is Eq. 13 generalised at the stroke it makes:
/// at every frequency the reported `c_eq` is `equivalent_damping` at the velocity amplitude
/// of the damper's travel that the response with `c_eq` gives (the fixed point), and it
/// depends on the amplitude.
#[test]
fn equivalent_damping_is_the_fixed_point_at_the_stroke() {
    let mut spec = presets::quarter_car_stops();
    let damper = spec
        .elements
        .iter_mut()
        .find(|e| e.slopes.as_ref().is_some_and(|s| s.len() > 2))
        .expect("a multi-slope damper");
    let name = damper.name.clone();
    let (slopes, bps) = (
        damper.slopes.clone().unwrap(),
        damper.breakpoints.clone().unwrap(),
    );
    let model = ModelSource::from(spec);
    let travel = format!("{name}.travel");
    let mut by_amplitude = Vec::new();
    for a in [0.005, 0.05] {
        let mut r = request(&[travel.as_str()], "equivalent");
        (r.f_min, r.f_max, r.points, r.amplitude) = (0.5, 20.0, 40, Some(a));
        let rep = frf(&model, &r).unwrap();
        assert_eq!(rep.equivalent.len(), 1);
        for (k, &f) in rep.freqs.iter().enumerate() {
            let v = 2.0 * std::f64::consts::PI * f * a * rep.response[k][0].norm();
            let want = equivalent_damping(&slopes, &bps, v).unwrap();
            let c = rep.equivalent[0].1[k];
            assert!((c - want).abs() < 1e-10 * want, "{f} Hz: {c} vs {want}");
        }
        by_amplitude.push(rep.equivalent[0].1.clone());
    }
    assert!(
        by_amplitude[0]
            .iter()
            .zip(&by_amplitude[1])
            .any(|(x, y)| (x - y).abs() > 1e-3 * x),
        "the equivalent damping must depend on the stroke"
    );
}

/// The response PSD on an ISO 8608 road is `|H|^2 Gd(f / v) / v`, with `Gd(n) = Gd(n0)
/// (n / n0)^-2` and class C's `Gd(n0) = 256e-6 m^3` at `n0 = 0.1` cycles/m (ISO 8608
/// Table 1's geometric mean); the r.m.s. is the trapezoidal integral.
#[test]
fn the_response_psd_is_the_squared_response_times_the_road_spectrum() {
    let model = ModelSource::preset("half-car").unwrap();
    let mut r = request(&["body.z.acc", "front_tyre.force"], "nominal");
    r.road = Some("iso8608:C".into());
    r.speed = Some(25.0);
    let rep = frf(&model, &r).unwrap();
    let psd = rep.psd.as_ref().unwrap();
    let rms = rep.rms.as_ref().unwrap();
    for i in 0..2 {
        let mut var = 0.0;
        for (k, &f) in rep.freqs.iter().enumerate() {
            let n = f / 25.0;
            let gd = 256e-6 * (n / 0.1).powi(-2);
            let want = rep.response[k][i].norm_sqr() * gd / 25.0;
            assert!((psd[k][i] - want).abs() <= 1e-12 * want, "{f} Hz");
            if k > 0 {
                var += 0.5 * (psd[k][i] + psd[k - 1][i]) * (f - rep.freqs[k - 1]);
            }
        }
        assert!((rms[i] - var.sqrt()).abs() <= 1e-12 * rms[i]);
    }
}

#[test]
fn bad_requests_name_the_option() {
    let model = ModelSource::preset("half-car").unwrap();
    let err = |r: FrfRequest| frf(&model, &r).unwrap_err().to_string();
    assert!(err(request(&["nope"], "nominal")).contains("`outputs`"));
    let mut r = request(&["body.z"; 20], "nominal");
    r.points = 100_000;
    assert!(err(r).contains("`points`"));
    assert!(err(request(&[], "nominal")).contains("`outputs`"));
    let mut r = request(&["body.z"], "nominal");
    r.track = Some("middle".into());
    assert!(err(r).contains("`track`"));
    assert!(err(request(&["body.z"], "equivalent")).contains("`amplitude`"));
    let mut r = request(&["body.z"], "nominal");
    r.amplitude = Some(0.01);
    assert!(err(r).contains("`amplitude`"));
    assert!(err(request(&["body.z"], "front_damper=sideways")).contains("`regime`"));
    let mut r = request(&["body.z"], "nominal");
    r.road = Some("bump:0.1:1".into());
    assert!(err(r).contains("`road`"));
    let mut r = request(&["body.z"], "nominal");
    (r.f_min, r.f_max) = (5.0, 1.0);
    assert!(err(r).contains("`f_max`"));
    // `speed` sets the delays between the tracks: the model's own speed changed to it gives
    // the same numbers.
    let mut r = request(&["body.z", "rear_tyre.force"], "nominal");
    r.speed = Some(10.0);
    let given = frf(&model, &r).unwrap();
    let mut spec = presets::half_car();
    spec.speed = Some(10.0);
    let own = frf(
        &ModelSource::from(spec),
        &request(&["body.z", "rear_tyre.force"], "nominal"),
    )
    .unwrap();
    assert_eq!(given.response, own.response);
    assert_ne!(
        given.response,
        frf(&model, &request(&["body.z", "rear_tyre.force"], "nominal"))
            .unwrap()
            .response
    );
}

/// The r.m.s. the response PSD predicts on an ISO 8608 road is what a long ride over a
/// realisation of that road measures in the time domain, for the linearised half car: body
/// acceleration, suspension travel and dynamic tyre load within 2 % over 4 km at 20 m/s
/// (FRF over the realisation's band, 0.011-2.83 cycles/m, 4000 frequencies). The
/// statistical error is that of the realisation: its own road r.m.s. lies 2.1 % below the
/// band's (checked here too, so that a change of generator shows up as such); a factor-2
/// slip in the one-sided PSD or in `Gd(n) / v` would be 41 %.
#[test]
fn the_psd_rms_is_what_a_long_ride_measures() {
    let mut spec = presets::half_car();
    for e in &mut spec.elements {
        if let Some(s) = e.slopes.take() {
            e.breakpoints = None;
            e.damping = Some(s.iter().sum::<f64>() / s.len() as f64);
        }
    }
    let model = ModelSource::from(spec);
    let v = 20.0;
    let ride = jounce::study::ride::RideRequest {
        road: "iso8608:C".into(),
        speed: v,
        length: 4000.0,
        ..Default::default()
    };
    let rep = jounce::study::ride::prepare(&model, &ride)
        .unwrap()
        .run(None)
        .unwrap();
    let metric = |n: &str| rep.metrics.iter().find(|m| m.name == n).unwrap().value;
    let outputs = [
        ("body.z.acc", "body.acc.rms"),
        ("front_spring.travel", "front_spring.travel.rms"),
        ("rear_spring.travel", "rear_spring.travel.rms"),
        ("front_tyre.force", "front_tyre.dynamic_load.rms"),
        ("rear_tyre.force", "rear_tyre.dynamic_load.rms"),
    ];
    let names: Vec<&str> = outputs.iter().map(|o| o.0).collect();
    let mut r = request(&names, "nominal");
    (r.f_min, r.f_max, r.points) = (0.011 * v, 2.83 * v, 4000);
    r.road = Some("iso8608:C".into());
    let f = frf(&model, &r).unwrap();
    let rms = f.rms.unwrap();
    for ((out, m), want) in outputs.iter().zip(&rms) {
        let got = metric(m);
        assert!(
            (got / want - 1.0).abs() < 0.02,
            "{out}: ride {got} vs psd {want}"
        );
    }
    let band = (256e-6 * 0.1f64.powi(2) * (1.0 / 0.011 - 1.0 / 2.83)).sqrt();
    let road = metric("road.front.rms");
    assert!(
        (road / band - 1.0).abs() < 0.03,
        "road {road} vs band {band}"
    );
}

/// A phase is given only where the response is more than rounding: the symmetric full car
/// under the same road at every track (each axle at its delay) neither rolls nor loads its
/// anti-roll bars, and the LU solve leaves those responses at 1e-17 to 1e-11 of their units;
/// frf.csv gives their magnitudes and NaN for their phases, at every frequency. The body's
/// heave and pitch keep theirs, and with the road under one wheel alone the roll and the bar
/// are real responses with phases. The heave's phase is the same either way it is computed
/// (the rows and the complex responses).
#[test]
fn a_phase_is_nan_where_the_response_is_rounding() {
    let model = ModelSource::preset("full-car").unwrap();
    let zero = ["body.roll", "body.roll.acc", "front_anti_roll_bar.force"];
    let real = ["body.z", "body.pitch", "front_left_tyre.force"];
    let names: Vec<&str> = zero.iter().chain(&real).copied().collect();
    let rep = frf(&model, &request(&names, "nominal")).unwrap();
    let rows = rep.rows();
    let col = |name: &str, what: &str| {
        rep.columns()
            .iter()
            .position(|c| *c == format!("{name}.{what}"))
            .unwrap()
    };
    for (k, row) in rows.iter().enumerate() {
        for name in zero {
            let (mag, phase) = (row[col(name, "mag")], row[col(name, "phase_deg")]);
            assert!(mag < 1e-9, "{name} at {} Hz: {mag}", row[0]);
            assert!(phase.is_nan(), "{name} at {} Hz: phase {phase}", row[0]);
        }
        for (i, name) in real.iter().enumerate() {
            let phase = row[col(name, "phase_deg")];
            assert!(phase.is_finite(), "{name} at {} Hz", row[0]);
            let h = rep.response[k][zero.len() + i];
            assert_eq!(phase, h.arg().to_degrees(), "{name}");
        }
    }
    let one = FrfRequest {
        track: Some("front_left".into()),
        ..request(&names, "nominal")
    };
    let rep = frf(&model, &one).unwrap();
    assert!(rep.phase_resolved.iter().flatten().all(|&r| r));
    for row in rep.rows() {
        assert!(row[1..].iter().all(|v| v.is_finite()), "{row:?}");
    }
}
