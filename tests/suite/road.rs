//! Road inputs into vehicles: profiles (bump, pothole, sampled ISO 8608 roads) whose knots are
//! forcing breakpoints of the exact integrator, and sums of harmonics; each against an
//! independent reference (a closed form derived by hand for a linear oscillator, Dopri5 at
//! rtol 1e-12, the road itself under each track).

use jounce::error::Spelling;
use jounce::exact::Exact;
use jounce::integrators::{Dopri5, Rk4};
use jounce::model::iso8608::{HarmonicProfile, Iso8608Class};
use jounce::model::profile::Profile;
use jounce::model::vehicle::{
    BodySpec, ElementKind, ElementSpec, OnVehicle, Road, Surface, TrackSpec, Vehicle, VehicleSpec,
    presets, with_vehicle,
};
use jounce::model::{Declared, HybridSystem, State};
use jounce::{SolveOptions, solve};

/// Dopri5 at rtol 1e-12, atol 1e-14: the reference integrator of these tests.
fn tight<const N: usize>() -> Dopri5<N> {
    Dopri5::new().tolerances(1e-12, 1e-14)
}

fn dense() -> SolveOptions {
    SolveOptions {
        dense: true,
        ..SolveOptions::default()
    }
}

/// One body on a spring (and optionally a damper) standing on the road.
fn oscillator(m: f64, k: f64, c: f64, speed: f64) -> VehicleSpec {
    let mut spring = ElementSpec::new("spring", ElementKind::Spring)
        .between("body", None)
        .stiffness(k);
    spring.road = Some("road".into());
    let mut elements = vec![spring];
    if c > 0.0 {
        let mut d = ElementSpec::new("damper", ElementKind::Damper).between("body", None);
        d.damping = Some(c);
        d.road = Some("road".into());
        elements.push(d);
    }
    VehicleSpec {
        name: "oscillator".into(),
        description: String::new(),
        gravity: 9.81,
        speed: Some(speed),
        bodies: vec![BodySpec {
            name: "body".into(),
            mass: m,
            pitch_inertia: None,
            roll_inertia: None,
            points: Default::default(),
        }],
        tracks: vec![TrackSpec {
            name: "road".into(),
            x: 0.0,
            phase: 0.0,
        }],
        elements,
    }
}

/// The undamped oscillator `x'' + w^2 x = w^2 z(t)` over a smoothstep bump, in closed form:
/// on each cubic piece of `z` the particular solution is `z - z''/w^2` (z'''' = 0), and the
/// free solution is matched to position and velocity at every knot.
fn bump_closed_form(w: f64, t0: f64, tau: f64, h: f64, t: f64) -> (f64, f64) {
    // piece k on [t0 + k tau, t0 + (k+1) tau): sign s, z = h (b + s (3u^2 - 2u^3)), u = (t - start)/tau
    let piece = |k: usize, t: f64| -> (f64, f64, f64, f64) {
        let (base, s) = if k == 0 { (0.0, 1.0) } else { (1.0, -1.0) };
        let u = (t - t0 - k as f64 * tau) / tau;
        let z = h * (base + s * (3.0 * u * u - 2.0 * u * u * u));
        let z1 = h * s * (6.0 * u - 6.0 * u * u) / tau;
        let z2 = h * s * (6.0 - 12.0 * u) / (tau * tau);
        let z3 = h * s * (-12.0) / (tau * tau * tau);
        (z, z1, z2, z3)
    };
    if t <= t0 {
        return (0.0, 0.0);
    }
    let (mut x, mut v) = (0.0, 0.0);
    let mut start = t0;
    for k in 0..3 {
        let end = if k < 2 { start + tau } else { f64::INFINITY };
        // particular solution and its rate at time tt on this piece
        let xp = |tt: f64| -> (f64, f64) {
            if k == 2 {
                (0.0, 0.0)
            } else {
                let (z, z1, z2, z3) = piece(k, tt);
                (z - z2 / (w * w), z1 - z3 / (w * w))
            }
        };
        let (p0, q0) = xp(start);
        let (a, b) = (x - p0, (v - q0) / w);
        let tt = t.min(end);
        let s = tt - start;
        let (p, q) = xp(tt);
        x = p + a * (w * s).cos() + b * (w * s).sin();
        v = q - a * w * (w * s).sin() + b * w * (w * s).cos();
        if t <= end {
            return (x, v);
        }
        start = end;
    }
    (x, v)
}

/// A bump under an undamped oscillator: the exact integrator's trajectory and its peak
/// against the closed form, and Dopri5 and RK4 (which end their steps on the knots too)
/// within their own accuracy.
#[test]
fn bump_response_matches_the_closed_form() {
    let (m, k, v): (f64, f64, f64) = (300.0, 30e3, 5.0);
    let w = (k / m).sqrt(); // 10 rad/s
    let (x0, len, h) = (1.0, 0.6, 0.03);
    let spec = oscillator(m, k, 0.0, v);
    let road = Road::surface(Surface::Profile(Profile::bump(x0, len, h).unwrap()));
    let car = Vehicle::<2>::system(&spec, road).unwrap();
    let ivp = car.description().ivp_at_rest(2.0);
    let (t0, tau) = (x0 / v, 0.5 * len / v);
    let ex = solve(&car, &mut Exact::new(), &ivp, &dense()).unwrap();
    let dp = solve(&car, &mut tight(), &ivp, &dense()).unwrap();
    let rk = solve(&car, &mut Rk4::new(1e-4), &ivp, &dense()).unwrap();
    let (mut worst_ex, mut worst_dp, mut worst_rk) = (0.0f64, 0.0f64, 0.0f64);
    let (mut peak_ref, mut peak_ex) = (0.0f64, 0.0f64);
    for i in 0..=4000 {
        let t = 2.0 * i as f64 / 4000.0;
        let (x, xd) = bump_closed_form(w, t0, tau, h, t);
        let want = State::<2>::new(x, xd);
        let scale = h * w;
        worst_ex = worst_ex.max((ex.eval(t).unwrap() - want).amax() / scale);
        worst_dp = worst_dp.max((dp.eval(t).unwrap() - want).amax() / scale);
        worst_rk = worst_rk.max((rk.eval(t).unwrap() - want).amax() / scale);
        peak_ref = peak_ref.max(x);
        peak_ex = peak_ex.max(ex.eval(t).unwrap()[0]);
    }
    println!(
        "bump: exact {worst_ex:.2e}, dopri5 {worst_dp:.2e}, rk4 {worst_rk:.2e} (relative to h w)"
    );
    assert!(worst_ex < 1e-13, "exact {worst_ex}");
    assert!(worst_dp < 1e-10, "dopri5 {worst_dp}");
    assert!(worst_rk < 1e-9, "rk4 {worst_rk}");
    // The peak on a 0.5 ms grid: the same samples of both, so equal to the trajectory's accuracy.
    assert!(
        (peak_ex - peak_ref).abs() < 1e-14,
        "{peak_ex} vs {peak_ref}"
    );
    assert!(
        peak_ref > 0.5 * h,
        "the bump excites the oscillator: peak {peak_ref}"
    );
}

/// A damped oscillator over a sampled cubic-spline road and a linear one: exact against
/// Dopri5 at rtol 1e-12 (both step onto every knot).
#[test]
fn sampled_profiles_exact_against_dopri5() {
    let spec = oscillator(300.0, 30e3, 1500.0, 10.0);
    let iso = HarmonicProfile::iso8608(Iso8608Class::D, 0.05, 3.0, 200, 7).unwrap();
    for cubic in [false, true] {
        let p = iso.sampled(40.0, 0.1, cubic).unwrap();
        let car = Vehicle::<2>::system(&spec, Road::surface(Surface::Profile(p))).unwrap();
        let ivp = car.description().ivp_at_rest(4.0);
        let ex = solve(&car, &mut Exact::new(), &ivp, &dense()).unwrap();
        let dp = solve(&car, &mut tight(), &ivp, &dense()).unwrap();
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        for i in 0..=2000 {
            let t = 4.0 * i as f64 / 2000.0;
            let (a, b) = (ex.eval(t).unwrap(), dp.eval(t).unwrap());
            worst = worst.max((a - b).amax());
            scale = scale.max(b.amax());
        }
        println!(
            "sampled (cubic {cubic}): |exact - dopri5| {:.2e} of {scale:.3e}",
            worst
        );
        assert!(worst < 1e-9 * scale, "cubic {cubic}: {worst} of {scale}");
        assert!(ex.stats.accepted_steps >= 400, "a step per knot at least");
    }
}

/// A sum of harmonics as a surface equals the same road sampled finely; every track of the
/// half car sees the road delayed by its distance behind the front axle.
#[test]
fn half_car_tracks_see_the_road_with_their_wheelbase_delay() {
    let spec = presets::preset("half-car").unwrap();
    let v = spec.speed.unwrap();
    let iso = HarmonicProfile::iso8608(Iso8608Class::C, 0.05, 3.0, 64, 3).unwrap();
    let harm = Vehicle::<8>::system(&spec, Road::surface(Surface::Harmonics(iso.clone()))).unwrap();
    let prof = Vehicle::<8>::system(
        &spec,
        Road::surface(Surface::Profile(iso.sampled(200.0, 0.01, true).unwrap())),
    )
    .unwrap();
    let wheelbase = presets::A_FRONT + presets::B_REAR;
    for t in [0.0, 0.7, 1.3, 4.0] {
        for (tr, behind) in [(0, 0.0), (1, wheelbase)] {
            let want = if v * t >= behind {
                iso.height(v * t - behind)
            } else {
                iso.height(0.0)
            };
            let (zh, _) = harm.description().track(tr, t);
            let (zp, _) = prof.description().track(tr, t);
            if v * t >= behind {
                assert!((zh - want).abs() < 1e-13, "harmonics, track {tr} at {t}");
            }
            assert!(
                (zp - want).abs() < 2e-7,
                "profile, track {tr} at {t}: {zp} vs {want}"
            );
        }
    }
    // And the runs agree (one track, so that no wheel meets the road before its start, where
    // harmonics continue and a profile holds its first value): exact on the harmonics
    // (forcing terms) vs exact on the fine spline of the same road.
    let mut qc = presets::preset("paper").unwrap();
    qc.speed = Some(v);
    let harm = Vehicle::<4>::system(&qc, Road::surface(Surface::Harmonics(iso.clone()))).unwrap();
    let prof = Vehicle::<4>::system(
        &qc,
        Road::surface(Surface::Profile(iso.sampled(200.0, 0.01, true).unwrap())),
    )
    .unwrap();
    let ivp = harm.description().ivp_at_rest(3.0);
    let a = solve(&harm, &mut Exact::new(), &ivp, &dense()).unwrap();
    let b = solve(&prof, &mut Exact::new(), &ivp, &dense()).unwrap();
    let (xa, xb) = (a.eval(3.0).unwrap(), b.eval(3.0).unwrap());
    println!(
        "harmonics vs spline sampled every 0.01 m: {:.2e} of {:.2e}",
        (xa - xb).amax(),
        xa.amax()
    );
    assert!((xa - xb).amax() < 1e-6 * xa.amax(), "{xa} vs {xb}");
}

/// A pothole deep enough to throw the wheel of quarter-car-stops off the road: lift-off and
/// landing found by exact and by Dopri5 at the same instants.
#[test]
fn pothole_lifts_the_wheel_and_both_integrators_agree() {
    let mut spec = presets::preset("quarter-car-stops").unwrap();
    spec.speed = Some(15.0);
    let road = Road::surface(Surface::Profile(Profile::pothole(3.0, 0.4, 0.08).unwrap()));
    let car = Vehicle::<4>::system(&spec, road).unwrap();
    let ivp = car.description().ivp_at_rest(1.0);
    let ex = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    let dp = solve(&car, &mut tight(), &ivp, &SolveOptions::default()).unwrap();
    let tyre = car.guard_id("tyre").expect("a tyre guard");
    let lifts = ex
        .events
        .iter()
        .filter(|e| e.guards.contains(&tyre))
        .count();
    assert!(
        lifts >= 2,
        "the wheel leaves the road and lands: {lifts} tyre events"
    );
    assert_eq!(ex.events.len(), dp.events.len());
    let worst = ex
        .events
        .iter()
        .zip(&dp.events)
        .map(|(a, b)| {
            assert_eq!(a.guards, b.guards);
            (a.t - b.t).abs()
        })
        .fold(0.0, f64::max);
    println!(
        "pothole: {} events, worst instant gap {worst:.2e} s",
        ex.events.len()
    );
    assert!(worst < 1e-9, "{worst}");
}

/// Left and right wheel paths: the full car's right tracks get their own surface, the left
/// ones the default; a track the model lacks is refused by name.
#[test]
fn per_track_surfaces_and_bad_track_names() {
    let spec = presets::preset("full-car").unwrap();
    let left = Profile::bump(2.0, 0.5, 0.05).unwrap();
    let right = Profile::ramp(4.0, 1.0, 0.02).unwrap();
    let mut road = Road::surface(Surface::Profile(left.clone()));
    for t in spec.tracks.iter().filter(|t| t.name.ends_with("right")) {
        road = road.with_track(&t.name, Surface::Profile(right.clone()));
    }
    let car = Vehicle::<14>::system(&spec, road).unwrap();
    let v = spec.speed.unwrap();
    let x_front = spec.tracks.iter().map(|t| t.x).fold(f64::MIN, f64::max);
    for (i, t) in spec.tracks.iter().enumerate() {
        for time in [0.05, 0.12, 0.2, 0.3, 0.5] {
            let dist = v * time - (x_front - t.x);
            let p = if t.name.ends_with("right") {
                &right
            } else {
                &left
            };
            let want = p.value(dist);
            let (z, _) = car.description().track(i, time);
            assert!(
                (z - want).abs() < 1e-15,
                "{} at {time}: {z} vs {want}",
                t.name
            );
        }
    }
    let ivp = car.description().ivp_at_rest(1.0);
    let sol = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    assert_eq!(sol.t_final, 1.0);
    let bad = Road::surface(Surface::Flat).with_track("nowhere", Surface::Flat);
    let e = Vehicle::<14>::new(&spec, bad).unwrap_err().to_string();
    assert!(e.contains("nowhere"), "{e}");
    let mut no_speed = presets::preset("paper").unwrap();
    no_speed.speed = None;
    let e = Vehicle::<4>::new(&no_speed, Road::surface(Surface::Profile(left)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("speed"), "{e}");
    let _ = car.next_breakpoint(jounce::model::vehicle::VehicleMode(0), 0.0);
}

// ---------------------------------------------------------------------------------------
// Ride metrics (ISO 2631-1 weighting in the state, r.m.s. against the analytic spectrum).

use jounce::analysis::frf::road_frf;
use jounce::analysis::ride::{RideOptions, ride};
use jounce::analysis::weighting::Weighting;
use jounce::model::QuarterCarParams;
use jounce::model::vehicle::HarmonicRoad;
use jounce::nalgebra::Complex;

/// Amplitude and phase of the `w` component of samples `(t, y)` spanning whole periods.
fn phasor(rows: &[(f64, f64)], w: f64) -> Complex<f64> {
    let n = rows.len() as f64;
    let (mut c, mut s) = (0.0, 0.0);
    for &(t, y) in rows {
        c += y * (w * t).cos();
        s += y * (w * t).sin();
    }
    Complex::new(2.0 * c / n, -2.0 * s / n)
}

/// The Wk filter appended to the state, solved by the exact integrator with the car: in
/// steady state under a harmonic road its output is the body acceleration times W(i w), the
/// weighting's own transfer function (magnitude and phase).
#[test]
fn weighted_acceleration_is_the_acceleration_times_the_weighting() {
    let spec = oscillator(300.0, 30e3, 1500.0, 10.0);
    for f in [0.5, 2.0, 5.0, 12.5, 40.0] {
        let road = HarmonicRoad {
            amplitude: 0.01,
            freq_hz: f,
        };
        let car = Vehicle::<2>::system(&spec, road).unwrap();
        // 1024 samples per period; keep the last 20 periods after 30 s.
        let opts = RideOptions {
            dt: 1.0 / (1024.0 * f),
            ..RideOptions::default()
        };
        let periods = 20.0;
        let t_end = 30.0 + periods / f;
        let mut rows = Vec::new();
        let mut keep = |r: &[f64]| {
            if r[0] >= 30.0 - 1e-9 && r[0] < t_end - 0.5 * opts.dt {
                rows.push((r[0], r[1], r[2]));
            }
            Ok(())
        };
        ride::<2, 10>(&car, t_end, &opts, Some(&mut keep)).unwrap();
        let w = 2.0 * std::f64::consts::PI * f;
        let a: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.1)).collect();
        let aw: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.2)).collect();
        let ratio = phasor(&aw, w) / phasor(&a, w);
        let want = Weighting::Wk.transfer(Complex::new(0.0, w));
        println!(
            "Wk at {f} Hz: in-state {:.9} / {:.6} rad, transfer {:.9} / {:.6} rad",
            ratio.norm(),
            ratio.arg(),
            want.norm(),
            want.arg()
        );
        assert!(
            (ratio - want).norm() < 1e-7 * want.norm(),
            "{f} Hz: {ratio} vs {want}"
        );
    }
}

/// The r.m.s. body acceleration of a linear quarter car (the paper's car with a symmetric
/// damper) over an ISO 8608 class C road, three ways: (1) the exact time-domain run,
/// trapezoidal mean on a 1 ms grid after the start transient has decayed; (2) the same
/// record's mean square in closed form, `sum_ij` of the harmonics' responses through an
/// independently written `H(i w)` (Cramer's rule on the 2-d.o.f. equations); (3) the
/// analytic `integral |H|^2 Gd(n) dn`. (1) = (2) to 1e-6; (2) differs from the infinite
/// record's `sum |Y_i|^2 / 2` by the record-length (statistical) error, bounded by the cross
/// terms `sum_{i != j} |Y_i Y_j| / (L |w_i - w_j|)`; that differs from (3) by the midpoint
/// rule over the bands.
#[test]
fn rms_over_an_iso_road_matches_the_integral_of_h_squared_gd() {
    let mut p = QuarterCarParams::paper();
    p.c2_compression = 1500.0;
    p.c2_rebound = 1500.0;
    let mut spec = presets::paper(&p);
    let v = 20.0;
    spec.speed = Some(v);
    let (n_min, n_max, count) = (0.05, 2.0, 256);
    let iso = HarmonicProfile::iso8608(Iso8608Class::C, n_min, n_max, count, 11).unwrap();
    let car = Vehicle::<4>::system(&spec, Road::surface(Surface::Harmonics(iso.clone()))).unwrap();
    let (t_s, t_end) = (10.0, 70.0);
    let opts = RideOptions {
        point: Some("body".into()),
        dt: 1e-3,
        ..RideOptions::default()
    };
    let mut rows = Vec::new();
    let mut keep = |r: &[f64]| {
        if r[0] >= t_s - 1e-9 {
            rows.push((r[0], r[1]));
        }
        Ok(())
    };
    let report = ride::<4, 12>(&car, t_end, &opts, Some(&mut keep)).unwrap();
    // (1) trapezoid over [t_s, t_end]
    let dt = opts.dt;
    let l = (rows.len() - 1) as f64 * dt;
    let mut s2: f64 = rows.iter().map(|r| r.1 * r.1).sum();
    s2 -= 0.5 * (rows[0].1.powi(2) + rows[rows.len() - 1].1.powi(2));
    let ms_time = s2 * dt / l;
    let (ta, tb) = (rows[0].0, rows[rows.len() - 1].0);
    // Independent H: body acceleration per metre of road.
    let h = |w: f64| -> Complex<f64> {
        let i = Complex::new(0.0, 1.0);
        let kt = p.k1 + i * w * p.c1;
        let ks = p.k2 + i * w * 1500.0;
        let d11 = -p.m1 * w * w + kt + ks;
        let d22 = -p.m2 * w * w + ks;
        let det = d11 * d22 - ks * ks;
        let z2 = ks * kt / det;
        -w * w * z2
    };
    let ys: Vec<(f64, Complex<f64>)> = (0..count)
        .map(|k| {
            let w = 2.0 * std::f64::consts::PI * iso.n[k] * v;
            (
                w,
                h(w) * Complex::from_polar(iso.amplitude[k], iso.phase[k]),
            )
        })
        .collect();
    // (2) exact mean square of sum Re(Y e^{iwt}) over [ta, tb]
    let int_exp = |w: f64| -> Complex<f64> {
        // integral_ta^tb e^{i w t} dt
        if w == 0.0 {
            Complex::new(tb - ta, 0.0)
        } else {
            (Complex::new(0.0, w * tb).exp() - Complex::new(0.0, w * ta).exp())
                / Complex::new(0.0, w)
        }
    };
    let (mut ms_closed, mut bound) = (0.0, 0.0);
    for (i, &(wi, yi)) in ys.iter().enumerate() {
        for (j, &(wj, yj)) in ys.iter().enumerate() {
            // Re(A) Re(B) = (Re(A B) + Re(A conj B)) / 2
            let v =
                0.5 * ((yi * yj * int_exp(wi + wj)).re + (yi * yj.conj() * int_exp(wi - wj)).re);
            ms_closed += v;
            if i != j {
                bound += yi.norm() * yj.norm() / ((tb - ta) * (wi - wj).abs());
            }
        }
    }
    ms_closed /= tb - ta;
    let ms_infinite: f64 = ys.iter().map(|(_, y)| y.norm_sqr() / 2.0).sum();
    // (3) integral of |H|^2 Gd over the band, Simpson with 20,000 panels
    let m = 20_000;
    let dn = (n_max - n_min) / m as f64;
    let g = |n: f64| h(2.0 * std::f64::consts::PI * n * v).norm_sqr() * Iso8608Class::C.gd(n);
    let mut acc = g(n_min) + g(n_max);
    for k in 1..m {
        acc += g(n_min + k as f64 * dn) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    let ms_analytic = acc * dn / 3.0;
    println!(
        "rms body acc: time domain {:.6e}, record closed form {:.6e}, infinite record {:.6e}, integral |H|^2 Gd {:.6e}",
        ms_time.sqrt(),
        ms_closed.sqrt(),
        ms_infinite.sqrt(),
        ms_analytic.sqrt()
    );
    println!(
        "record-length (statistical) error of the mean square: {:.2e} relative (bound {:.2e}); midpoint rule {:.2e}",
        (ms_closed - ms_infinite).abs() / ms_infinite,
        bound / ms_infinite,
        (ms_infinite - ms_analytic).abs() / ms_analytic
    );
    assert!(
        (ms_time - ms_closed).abs() < 1e-6 * ms_closed,
        "{ms_time} vs {ms_closed}"
    );
    assert!(
        (ms_closed - ms_infinite).abs() <= bound,
        "record error beyond its bound"
    );
    assert!((ms_infinite - ms_analytic).abs() < 0.02 * ms_analytic);
    assert!(
        (ms_time - ms_analytic).abs() <= bound + 0.02 * ms_analytic,
        "time domain {ms_time} vs analytic {ms_analytic}"
    );
    // The report's own r.m.s. (whole record from rest) is a trapezoidal mean of the same grid.
    let r = report
        .metrics
        .iter()
        .find(|m| m.name == "body.acc.rms")
        .unwrap();
    assert!(r.value > 0.5 * ms_time.sqrt() && r.value < 2.0 * ms_time.sqrt());
    // The library's response PSD |H|^2 Gd(f/v)/v, integrated over the same band in time
    // frequency, equals the hand-written integral.
    let mode = car.description().ivp_at_rest(1.0).mode;
    let mut row = jounce::nalgebra::SVector::<f64, 4>::zeros();
    row[3] = 1.0; // body.vz; with acceleration = true the PSD is of d(body.vz)/dt
    let (f_lo, f_hi) = (n_min * v, n_max * v);
    let fm = 20_000;
    let dfm = (f_hi - f_lo) / fm as f64;
    let fs: Vec<f64> = (0..=fm).map(|k| f_lo + k as f64 * dfm).collect();
    let psd = jounce::analysis::frf::road_response_psd(
        &car,
        mode,
        0,
        &row,
        true,
        jounce::analysis::frf::IsoRoad {
            class: Iso8608Class::C,
            speed: v,
        },
        &fs,
    )
    .unwrap();
    let mut acc = psd[0] + psd[fm];
    for (k, p) in psd.iter().enumerate().take(fm).skip(1) {
        acc += p * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    let ms_psd = acc * dfm / 3.0;
    assert!(
        (ms_psd - ms_analytic).abs() < 1e-9 * ms_analytic,
        "{ms_psd} vs {ms_analytic}"
    );
    // The library's frequency response of the mode equals the hand-written H.
    let freqs = [0.7, 1.3, 9.0, 25.0];
    let frf = road_frf(&car, mode, 0, &freqs).unwrap();
    for (f, x) in freqs.iter().zip(&frf) {
        let w = 2.0 * std::f64::consts::PI * f;
        let acc = x[3] * Complex::new(0.0, w); // body.vz phasor times i w
        assert!((acc - h(w)).norm() < 1e-10 * h(w).norm(), "{f} Hz");
    }
}

/// Time in the air and on the stops from the ride report against the event log of a plain
/// run over the same pothole; tyre loads against the static load.
#[test]
fn ride_fractions_follow_the_event_log() {
    let mut spec = presets::preset("quarter-car-stops").unwrap();
    spec.speed = Some(15.0);
    let road = Road::surface(Surface::Profile(Profile::pothole(3.0, 0.4, 0.08).unwrap()));
    let car = Vehicle::<4>::system(&spec, road).unwrap();
    let t_end = 1.0;
    let report = ride::<4, 12>(&car, t_end, &RideOptions::default(), None).unwrap();
    let sol = solve(
        &car,
        &mut Exact::new(),
        &car.description().ivp_at_rest(t_end),
        &SolveOptions::default(),
    )
    .unwrap();
    let v = car.description();
    let tyre = v.element_names().iter().position(|n| *n == "tyre").unwrap();
    let mut airborne = 0.0;
    let mut since = None;
    for e in &sol.events {
        let before = v.regime_name(tyre, e.mode_before) != "contact";
        let after = v.regime_name(tyre, e.mode_after) != "contact";
        if !before && after {
            since = Some(e.t);
        }
        if before && !after {
            airborne += e.t - since.take().unwrap();
        }
    }
    if let Some(s) = since {
        airborne += t_end - s;
    }
    let got = report
        .metrics
        .iter()
        .find(|m| m.name == "tyre.airborne_fraction")
        .unwrap()
        .value;
    println!("airborne: report {got}, events {}", airborne / t_end);
    assert!(airborne > 0.0);
    assert!(
        (got - airborne / t_end).abs() < 1e-9,
        "{got} vs {}",
        airborne / t_end
    );
    assert_eq!(report.events, sol.events.len());
    let ratio = report
        .metrics
        .iter()
        .find(|m| m.name == "tyre.dynamic_load.ratio")
        .unwrap()
        .value;
    assert!(ratio > 0.0 && ratio < 1.5, "{ratio}");
}

/// The `quarter-car-stops` preset at `speed` m/s over `length` m of an ISO 8608 class E road
/// (1,000 harmonics, seed 1, sampled every 0.05 m).
fn stops_on_class_e(speed: f64, length: f64) -> jounce::model::Declared<Vehicle<4>, 4> {
    let mut spec = presets::preset("quarter-car-stops").unwrap();
    spec.speed = Some(speed);
    let iso = HarmonicProfile::iso8608(Iso8608Class::E, 0.011, 2.83, 1000, 1).unwrap();
    let profile = iso.sampled(length, 0.05, false).unwrap();
    Vehicle::<4>::system(&spec, Road::surface(Surface::Profile(profile))).unwrap()
}

/// The quarter car with stops over 1 km of a rough road (ISO 8608 class E at 20 m/s, 50 s),
/// where the wheel leaves the road hundreds of times: the exact integrator with its
/// certificate (the default), with the certificate off, and Dopri5 at rtol 1e-12 log the same
/// switches. This comparison found a touchdown and lift-off pair, 15 ms apart at 9.23 s, that
/// one exact scan missed: the touchdown guard started within rounding of zero after the
/// lift-off, and the root finder took a zero of the noise at the step's start for the crossing.
#[test]
fn a_rough_road_logs_the_same_switches_with_and_without_the_certificate_and_with_dopri5() {
    let car = stops_on_class_e(20.0, 1000.0);
    let ivp = car.description().ivp_at_rest(50.0);
    let opts = SolveOptions::default();
    let mut certified = Exact::new();
    let a = solve(&car, &mut certified, &ivp, &opts).unwrap();
    let b = solve(&car, &mut Exact::new().certified(false), &ivp, &opts).unwrap();
    let c = solve(&car, &mut tight(), &ivp, &opts).unwrap();
    let tyre = car.guard_id("tyre").expect("a tyre guard");
    let lifts = a.events.iter().filter(|e| e.guards.contains(&tyre)).count();
    assert!(lifts > 100, "{lifts} tyre events");
    // Most steps are on the road and certified; the airborne ones are not covered.
    assert!(
        certified.certified_steps() * 2 > a.stats.accepted_steps,
        "{} of {} steps certified",
        certified.certified_steps(),
        a.stats.accepted_steps
    );
    assert_eq!(certified.uncertified_steps(), 0);
    // What is compared is the set of switches (none missed, none extra, the same guards in
    // the same order). The instants themselves agree to ~1e-12 s, except after the crossing
    // at 35.27 s, which is ill-conditioned (the guard's rate there is 1e-4 per s, so
    // state differences of 1e-15 move it by ~1e-11 s, and the later instants inherit that;
    // Dopri5's own error moves it by 1.3e-9 s): hence 1e-9 s between the exact scans.
    assert_same_switches(&a, &b, "certificate off", 1e-9);
    assert_same_switches(&a, &c, "Dopri5", 1e-8);
}

/// `a` and `other` (named `name`) log the same switches (none missed, none extra, the same
/// guards in the same order), at instants within `tol` s.
fn assert_same_switches<M, const N: usize>(
    a: &jounce::Solution<M, N>,
    other: &jounce::Solution<M, N>,
    name: &str,
    tol: f64,
) {
    assert_eq!(a.events.len(), other.events.len(), "{name}");
    let mut worst: f64 = 0.0;
    for (x, y) in a.events.iter().zip(&other.events) {
        assert_eq!(x.guards, y.guards, "{name} at {}", x.t);
        worst = worst.max((x.t - y.t).abs());
    }
    assert!(worst < tol, "{name}: worst instant gap {worst:e}");
    println!(
        "{name}: {} events, worst instant gap {worst:.2e} s",
        a.events.len()
    );
}

/// A wheel in the air over a rough road: the `quarter-car-stops` preset over 400 m of ISO 8608
/// class E at 25 m/s (16 s, about 1,300 switches, many of them lift-offs and touchdowns). In
/// the air the flow has no road term but the tyre's guard has, and the road can rise by
/// millimetres between two scan steps: before the exact integrator's steps ended on the
/// guard's knots there too, it missed four touchdown/lift-off pairs that Dopri5 found (the
/// first at 1.5598 s, where the wheel then sat 2 mm inside the road for 7 ms). Exact with and
/// without the certificate and Dopri5 (rtol 1e-12) log the same switches; instants within
/// 1e-12 s between the exact scans (6.8e-14 s measured) and 1e-10 s of Dopri5 (8.3e-12 s).
#[test]
fn a_wheel_in_the_air_over_a_rough_road_touches_down_where_dopri5_says() {
    let car = stops_on_class_e(25.0, 400.0);
    let ivp = car.description().ivp_at_rest(400.0 / 25.0);
    let opts = SolveOptions::default();
    let a = solve(&car, &mut Exact::new(), &ivp, &opts).unwrap();
    let b = solve(&car, &mut Exact::new().certified(false), &ivp, &opts).unwrap();
    let c = solve(&car, &mut tight(), &ivp, &opts).unwrap();
    let tyre = car.guard_id("tyre").expect("a tyre guard");
    let contacts = c.events.iter().filter(|e| e.guards.contains(&tyre)).count();
    assert!(contacts > 100, "{contacts} tyre events");
    assert_same_switches(&a, &b, "certificate off", 1e-12);
    assert_same_switches(&a, &c, "Dopri5", 1e-10);
}

/// A ride over ISO 8608 class C at 20 m/s.
fn iso_ride(length: f64, seed: u64, settle: Option<f64>) -> jounce::study::ride::RideRequest {
    jounce::study::ride::RideRequest {
        road: "iso8608:C".into(),
        speed: 20.0,
        length,
        seed,
        settle,
        ..jounce::study::ride::RideRequest::default()
    }
}

/// Every element's name and static force on a flat road.
fn static_loads(setup: &jounce::study::ride::RideSetup) -> jounce::Result<Vec<(String, f64)>> {
    struct StaticLoads;
    impl OnVehicle for StaticLoads {
        type Output = Vec<(String, f64)>;
        fn run<const N: usize, const W: usize>(
            self,
            car: Declared<Vehicle<N>, N>,
        ) -> jounce::Result<Self::Output> {
            let v = car.description();
            Ok(v.element_names()
                .iter()
                .map(|s| s.to_string())
                .zip(v.static_forces())
                .collect())
        }
    }
    with_vehicle(&setup.spec, setup.road.clone(), StaticLoads)
}

/// `RideSetup::history_names` assembles the car on level ground (a long road's tracks are
/// converted to time once, by the run): its names are those of the car on the ride's own road,
/// and every row the run writes has one value per name, on the full car with a second seed
/// under the right wheels and on the half car with a seat (a body the file does not list).
#[test]
fn a_rides_history_names_are_those_of_the_car_on_its_road() {
    use jounce::analysis::ride::ride_history_names;
    use jounce::study::ModelSource;
    use jounce::study::ride::prepare;
    struct Names<'a>(&'a RideOptions);
    impl OnVehicle for Names<'_> {
        type Output = Vec<(String, &'static str)>;
        fn run<const N: usize, const W: usize>(
            self,
            car: Declared<Vehicle<N>, N>,
        ) -> jounce::Result<Self::Output> {
            Ok(ride_history_names(&car, self.0))
        }
    }
    for (preset, right_seed) in [("full-car", Some(7)), ("half-car-seat", None)] {
        let req = jounce::study::ride::RideRequest {
            right_seed,
            ..iso_ride(20.0, 1, None)
        };
        let setup = prepare(&ModelSource::preset(preset).unwrap(), &req).unwrap();
        let names = setup.history_names().unwrap();
        let on_road = with_vehicle(&setup.spec, setup.road.clone(), Names(&setup.opts)).unwrap();
        assert_eq!(names, on_road, "{preset}");
        assert!(names.iter().any(|n| n.0.starts_with("road.")), "{preset}");
        let mut widths = std::collections::BTreeSet::new();
        let mut sink = |row: &[f64]| {
            widths.insert(row.len());
            Ok(())
        };
        setup.run(Some(&mut sink)).unwrap();
        assert_eq!(
            widths.into_iter().collect::<Vec<_>>(),
            [names.len()],
            "{preset}"
        );
    }
}

/// A ride starts at rest on the road as it is at the start (each track at its wheelbase
/// delay): on ISO class C roads whose height at the start is tens of millimetres off zero,
/// the tyre loads of the first grid row are the static loads (the weight each tyre carries,
/// computed on a flat road), and with no tyre damping nothing accelerates yet. Before, the
/// car started at its flat-road equilibrium: seed 1 loaded the tyre with 396 N instead of
/// 4365 N and seed 2 began 15 ms in the air.
#[test]
fn a_ride_starts_at_rest_on_the_road() {
    use jounce::study::ModelSource;
    use jounce::study::ride::prepare;
    for preset in ["quarter-car-stops", "half-car"] {
        let model = ModelSource::preset(preset).unwrap();
        for seed in 1..=3 {
            let setup = prepare(&model, &iso_ride(40.0, seed, None)).unwrap();
            let names = setup.history_names().unwrap();
            let mut first: Option<Vec<f64>> = None;
            let mut sink = |row: &[f64]| {
                first.get_or_insert_with(|| row.to_vec());
                Ok(())
            };
            let report = setup.run(Some(&mut sink)).unwrap();
            let first = first.unwrap();
            let road0 = names.iter().position(|n| n.0.starts_with("road.")).unwrap();
            if seed <= 2 {
                // (seed 1: -20.9 mm, seed 2: -29.7 mm under the front wheel)
                assert!(first[road0].abs() > 1e-2, "{preset} seed {seed}: road at 0");
            }
            let statics = static_loads(&setup).unwrap();
            for (name, load) in statics.iter().filter(|(n, _)| n.contains("tyre")) {
                let k = names
                    .iter()
                    .position(|n| n.0 == format!("{name}.force"))
                    .unwrap();
                assert!(
                    (first[k] - load).abs() < 1e-9 * load.abs(),
                    "{preset} seed {seed}: {name} carries {} N at the start, static {load} N",
                    first[k]
                );
            }
            if preset == "quarter-car-stops" {
                assert!(
                    first[1].abs() < 1e-9,
                    "body accelerates at rest: {}",
                    first[1]
                );
            }
            let airborne = report
                .metrics
                .iter()
                .find(|m| m.name == "tyre.airborne_fraction")
                .map_or(0.0, |m| m.value);
            assert_eq!(airborne, 0.0, "{preset} seed {seed}");
        }
    }
}

/// `settle` leaves the first seconds out of every metric: the weighted r.m.s. and VDV equal
/// the trapezoidal ones of the history's rows from `settle` on, the duration is the rest of
/// the run, and a settling time as long as the run is refused naming `--settle`.
#[test]
fn settle_leaves_the_start_out_of_the_metrics() {
    use jounce::study::ModelSource;
    use jounce::study::ride::prepare;
    let model = ModelSource::preset("half-car").unwrap();
    for settle in [None, Some(0.0), Some(0.75)] {
        let setup = prepare(&model, &iso_ride(60.0, 1, settle)).unwrap();
        let s = setup.opts.settle;
        let want = settle.unwrap_or(0.3);
        assert!(
            (s - want).abs() < 1e-15,
            "default: a tenth of the 3 s run, {s}"
        );
        let mut rows: Vec<(f64, f64)> = Vec::new();
        let mut sink = |row: &[f64]| {
            rows.push((row[0], row[2]));
            Ok(())
        };
        let report = setup.run(Some(&mut sink)).unwrap();
        let get = |n: &str| report.metrics.iter().find(|m| m.name == n).unwrap().value;
        let kept: Vec<f64> = rows
            .iter()
            .filter(|r| r.0 >= s - 1e-12)
            .map(|r| r.1)
            .collect();
        let dt = 1e-3;
        let trap = |p: i32| {
            let f = |v: f64| v.abs().powi(p);
            (kept.iter().map(|&v| f(v)).sum::<f64>() - 0.5 * (f(kept[0]) + f(kept[kept.len() - 1])))
                * dt
        };
        let span = (kept.len() - 1) as f64 * dt;
        let rms = (trap(2) / span).sqrt();
        let vdv = trap(4).powf(0.25);
        assert!(
            (get("body.acc.wk.rms") - rms).abs() < 1e-12 * rms,
            "settle {s}"
        );
        assert!(
            (get("body.acc.wk.vdv") - vdv).abs() < 1e-12 * vdv,
            "settle {s}"
        );
        assert!((get("duration") - (3.0 - s)).abs() < 1e-12);
        assert_eq!(get("settle"), s);
    }
    let e = prepare(&model, &iso_ride(60.0, 1, Some(3.0))).unwrap_err();
    assert!(e.render(Spelling::Flag).contains("--settle"), "{e}");
    assert!(e.render(Spelling::Keyword).contains("`settle`"), "{e}");
}

/// The half car with linear dampers (each at the mean of its two slopes): a linear model, for
/// which two runs over one road differ by a free response only.
fn linear_half_car() -> jounce::study::ModelSource {
    let mut spec = jounce::model::vehicle::presets::half_car();
    for e in spec
        .elements
        .iter_mut()
        .filter(|e| e.kind == jounce::model::vehicle::ElementKind::Damper)
    {
        let s = e.slopes.take().unwrap();
        e.breakpoints = None;
        e.damping = Some(s.iter().sum::<f64>() / s.len() as f64);
    }
    jounce::study::ModelSource::from(spec)
}

/// `lead_in` starts a ride at rest on level ground and eases the road in: the first row has
/// every road height 0, the static tyre loads and no acceleration; from `road_start` on every
/// track meets the road of the ride without a lead-in, shifted by `road_start` (to 1e-9 m);
/// and, the model being linear, the two responses differ by a free response that dies out
/// (superposition: the difference at the end is below 1e-7 of what it was at the start), for
/// both integrators. The metrics cover the road proper only.
#[test]
fn a_lead_in_starts_on_level_ground_and_meets_the_same_road() {
    use jounce::integrators::Method;
    use jounce::study::ride::prepare;
    let model = linear_half_car();
    let spec = model.spec.clone();
    let xs: Vec<f64> = spec.tracks.iter().map(|t| t.x).collect();
    let behind =
        xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
    assert!((behind - 2.8).abs() < 1e-12, "{behind}");
    // A lead-in that puts the road proper on the output grid: (7.2 + 2.8) / 20 = 0.5 s.
    let lead_in = 10.0 - behind;
    let k0 = (0.5 / iso_ride(1.0, 1, None).dt).round() as usize;
    assert_eq!(k0, 500);
    let methods = [
        Method::Exact,
        Method::Rk45 {
            rtol: 1e-10,
            atol: 1e-12,
        },
    ];
    for method in methods {
        let run = |lead: f64| {
            let req = jounce::study::ride::RideRequest {
                lead_in: lead,
                method,
                ..iso_ride(200.0, 1, None)
            };
            let setup = prepare(&model, &req).unwrap();
            let names = setup.history_names().unwrap();
            let mut rows: Vec<Vec<f64>> = Vec::new();
            let mut sink = |row: &[f64]| {
                rows.push(row.to_vec());
                Ok(())
            };
            let report = setup.run(Some(&mut sink)).unwrap();
            (setup, names, rows, report)
        };
        let (on, names, on_rows, on_report) = run(0.0);
        let (led, led_names, led_rows, led_report) = run(lead_in);
        assert_eq!(names, led_names);
        assert_eq!(on.road_start, 0.0);
        assert!((led.road_start - 0.5).abs() < 1e-15, "{}", led.road_start);
        assert!((led.t_end - 10.5).abs() < 1e-12, "{}", led.t_end);
        let roads: Vec<usize> = (0..names.len())
            .filter(|&i| names[i].0.starts_with("road."))
            .collect();
        assert_eq!(roads.len(), 2);
        // The first row: level ground, static loads, nothing moving.
        let first = &led_rows[0];
        for &r in &roads {
            assert_eq!(first[r], 0.0, "{}", names[r].0);
        }
        for (name, load) in static_loads(&led).unwrap() {
            let k = names
                .iter()
                .position(|n| n.0 == format!("{name}.force"))
                .unwrap();
            assert!(
                (first[k] - load).abs() <= 1e-9 * load.abs().max(1.0),
                "{name}: {} vs {load}",
                first[k]
            );
        }
        assert!(first[1].abs() < 1e-9, "{}", first[1]);
        // The same road from road_start on; the lead-in itself is smooth and starts at 0.
        for (k, row) in on_rows.iter().enumerate() {
            for &r in &roads {
                let d = (led_rows[k0 + k][r] - row[r]).abs();
                assert!(d < 1e-9, "{} at {}: {d}", names[r].0, row[0]);
            }
        }
        for w in led_rows[..=k0].windows(2) {
            for &r in &roads {
                // 20 m/s over a road of slope at most ~0.1: under 2.5 mm per 1 ms sample.
                assert!(
                    (w[1][r] - w[0][r]).abs() < 2.5e-3,
                    "{} jumps at {}",
                    names[r].0,
                    w[1][0]
                );
            }
        }
        // Superposition: the difference of the two responses is a free response.
        let diff = |k: usize| (led_rows[k0 + k][1] - on_rows[k][1]).abs();
        let n = on_rows.len();
        let early = (0..1000).map(diff).fold(0.0, f64::max);
        let late = (n - 1000..n).map(diff).fold(0.0, f64::max);
        assert!(
            early > 1e-2,
            "{method:?}: the two starts differ by {early} m/s^2 only"
        );
        // (measured: 0.73 m/s^2 at the start, 8e-10 at the end, for both)
        assert!(late < 1e-7 * early, "{method:?}: {late} left of {early}");
        // Metrics over the road proper: same duration, settle counted after the lead-in.
        let get = |r: &jounce::analysis::ride::RideReport, m: &str| {
            r.metrics.iter().find(|x| x.name == m).unwrap().value
        };
        assert!((get(&led_report, "duration") - get(&on_report, "duration")).abs() < 1e-9);
        assert!((get(&led_report, "settle") - (0.5 + get(&on_report, "settle"))).abs() < 1e-12);
    }
    for bad in [-1.0, f64::NAN, f64::INFINITY, 1e6] {
        let req = jounce::study::ride::RideRequest {
            lead_in: bad,
            ..iso_ride(40.0, 1, None)
        };
        let e = prepare(&model, &req).unwrap_err();
        assert!(e.render(Spelling::Flag).contains("--lead-in"), "{bad}: {e}");
        assert!(
            e.render(Spelling::Keyword).contains("`lead_in`"),
            "{bad}: {e}"
        );
    }
}

/// Each element's signal rates (`Vehicle::element_rates`: the time derivatives of its
/// deflection, rate and force along the mode's flow, from the signals' affine form) against a
/// fourth-order central difference of `element_signals` along the exact solution, at the
/// middle of steps (no knot or event inside the stencil): a quarter car through a pothole
/// that throws its wheel off the road onto its bump stop, a friction damper that sticks, a
/// skyhook that holds, and a full car on a different ISO 8608 road under each side (the anti-roll
/// bars twist). The ride's continuous peaks find their turning points from these rates.
#[test]
fn element_rates_are_the_derivatives_of_the_element_signals() {
    use jounce::model::vehicle::ElementSignals;
    fn check<const N: usize>(name: &str, spec: &VehicleSpec, road: Road, t_end: f64) {
        let car = Vehicle::<N>::system(spec, road).unwrap();
        let v = car.description();
        let sol = solve(&car, &mut Exact::new(), &v.ivp_at_rest(t_end), &dense()).unwrap();
        let flat = |s: &ElementSignals| -> Vec<f64> {
            let d = s.deflections.iter().flat_map(|&(d, r)| [d, r]);
            d.chain(s.forces.iter().copied()).collect()
        };
        let mut s = ElementSignals::default();
        let mut signal = |seg: &jounce::Segment<_, N>, t: f64| {
            v.element_signals(seg.mode, t, &seg.eval(t), &mut s);
            flat(&s)
        };
        let (mut worst, mut scale) = (Vec::new(), Vec::new());
        let mut regimes = std::collections::BTreeSet::new();
        for seg in sol.segments().iter().step_by(3) {
            let (a, b) = (seg.t_start, seg.t_end);
            if b - a < 1e-5 {
                continue;
            }
            let (t, h) = (0.5 * (a + b), (b - a) / 64.0);
            let mut d = |k: f64| {
                let (p, m) = (signal(seg, t + k * h), signal(seg, t - k * h));
                p.iter().zip(&m).map(|(p, m)| p - m).collect::<Vec<_>>()
            };
            let (d1, d2) = (d(1.0), d(2.0));
            let x = seg.eval(t);
            let mut r = ElementSignals::default();
            v.element_rates(seg.mode, t, &car.flow(seg.mode, t, &x), &mut r);
            let rates = flat(&r);
            worst.resize(rates.len(), 0.0f64);
            scale.resize(rates.len(), 0.0f64);
            for (i, rate) in rates.iter().enumerate() {
                let fd = (8.0 * d1[i] - d2[i]) / (12.0 * h);
                worst[i] = worst[i].max((fd - rate).abs());
                scale[i] = scale[i].max(rate.abs());
            }
            for (e, r) in v.regimes(seg.mode).into_iter().enumerate() {
                regimes.insert(v.regime_names(e)[r].clone());
            }
        }
        let rel = (worst.iter().zip(&scale))
            .map(|(w, s)| w / s.max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        println!(
            "{name}: rates within {rel:.1e} of each signal's largest rate; regimes {regimes:?}"
        );
        assert!(rel < 1e-7, "{name}: {worst:?} against {scale:?}");
        let want: &[&str] = match name {
            "quarter-car-stops" => &["airborne", "contact"],
            "quarter-car-friction" => &["stick", "slip+", "slip-"],
            "quarter-car-skyhook" => &["held+", "held-"],
            _ => &[],
        };
        for w in want {
            assert!(regimes.contains(*w), "{name}: no step in regime {w}");
        }
    }
    let pothole = |speed: f64, spec: &mut VehicleSpec| {
        spec.speed = Some(speed);
        Road::surface(Surface::Profile(Profile::pothole(1.0, 0.4, 0.08).unwrap()))
    };
    for name in [
        "quarter-car-stops",
        "quarter-car-friction",
        "quarter-car-skyhook",
    ] {
        let mut spec = presets::preset(name).unwrap();
        let road = pothole(15.0, &mut spec);
        check::<4>(name, &spec, road, 1.5);
    }
    let spec = presets::preset("full-car").unwrap();
    let iso = |seed: u64| {
        let h = HarmonicProfile::iso8608(Iso8608Class::C, 0.05, 2.0, 64, seed).unwrap();
        Surface::Profile(h.sampled(60.0, 0.05, true).unwrap())
    };
    let mut road = Road::surface(iso(1));
    for t in spec.tracks.iter().filter(|t| t.name.ends_with("right")) {
        road = road.with_track(&t.name, iso(2));
    }
    check::<14>("full-car", &spec, road, 1.0);
}

/// A sampled ISO 8608 road's heights at its knots (each block of samples from the harmonics'
/// phasors at its start, turned by one spacing's rotation sample by sample) against the direct
/// sum of cosines, `HarmonicProfile::height`, at every knot: 1 km of class C with 1,000
/// harmonics every 5 cm (20,001 knots, 20 blocks), and 3 km with 250 harmonics every 1 cm,
/// each within a small multiple of the rounding of the direct sum itself (whose arguments
/// `2 pi n x` reach 1e5 rad, rounded to about 1e-11 rad).
#[test]
fn a_sampled_iso_road_is_the_sum_of_its_harmonics_at_every_knot() {
    for (length, dx, count, seed) in [(1000.0, 0.05, 1000, 5), (3000.0, 0.01, 250, 9)] {
        let iso = HarmonicProfile::iso8608(Iso8608Class::C, 0.011, 2.83, count, seed).unwrap();
        let p = iso.sampled(length, dx, false).unwrap();
        let amplitude: f64 = iso.amplitude.iter().sum();
        let knots = (length / dx).round() as usize;
        let mut worst = 0.0f64;
        for i in 0..=knots {
            let x = i as f64 * dx;
            worst = worst.max((p.value(x) - iso.height(x)).abs());
        }
        // the direct sum's own rounding: its arguments are rounded to half an ulp of
        // 2 pi n_max x at the far end
        let argument = 0.5 * f64::EPSILON * 2.0 * std::f64::consts::PI * 2.83 * length;
        println!(
            "{length} m every {dx} m, {count} harmonics: within {:.2e} of the amplitudes' sum \
             ({worst:.2e} m; argument rounding {argument:.1e} rad)",
            worst / amplitude
        );
        assert!(worst < 4.0 * argument * amplitude, "{worst} of {amplitude}");
        assert!(worst < 1e-12 * amplitude, "{worst} of {amplitude}");
    }
}

/// The full car on one random path under both sides: its left and right dampers cross a few
/// 1e-15 s apart (the same motion, rounded differently), and under every integrator they are
/// one group, an event at one instant, however finely the integrator locates (the exact
/// integrator's time tolerance is 1e-15 of its step, below an ulp of the time): no two events
/// of a run within 1e-12 s of each other, and the same switches under exact and Dopri5.
#[test]
fn a_symmetric_cars_left_and_right_dampers_switch_as_one_event() {
    let spec = presets::preset("full-car").unwrap();
    let iso = HarmonicProfile::iso8608(Iso8608Class::C, 0.011, 2.83, 1000, 1).unwrap();
    let road = Road::surface(Surface::Profile(iso.sampled(300.0, 0.05, false).unwrap()));
    let car = Vehicle::<14>::system(&spec, road).unwrap();
    let ivp = car.description().ivp_at_rest(300.0 / spec.speed.unwrap());
    let opts = SolveOptions::default();
    let ex = solve(&car, &mut Exact::new(), &ivp, &opts).unwrap();
    let dp = solve(&car, &mut tight(), &ivp, &opts).unwrap();
    for (name, sol) in [("exact", &ex), ("dopri5", &dp)] {
        let close: Vec<_> = (sol.events.windows(2))
            .filter(|w| w[1].t - w[0].t < 1e-12)
            .map(|w| (w[0].t, w[1].t - w[0].t))
            .collect();
        let pairs = sol.events.iter().filter(|e| e.guards.len() >= 2).count();
        println!(
            "{name}: {} events, {pairs} of two or more guards, split pairs {close:?}",
            sol.events.len()
        );
        assert!(close.is_empty(), "{name}: events split {close:?}");
        assert!(
            pairs * 10 >= sol.events.len() * 9,
            "{name}: the pairs cross together"
        );
    }
    assert_eq!(ex.events.len(), dp.events.len());
    let worst = (ex.events.iter().zip(&dp.events))
        .map(|(a, b)| {
            assert_eq!(a.guards, b.guards, "at {}", a.t);
            (a.t - b.t).abs()
        })
        .fold(0.0, f64::max);
    println!("exact against dopri5: worst instant gap {worst:.2e} s");
    assert!(worst < 1e-9, "{worst}");
}

/// The half and the full car over 1 km of ISO C at 20 m/s from rest, the full car on one path
/// under both sides: its left and right dampers are twins, whose guards only rounding tells
/// apart. Each pair crosses as one event under every integrator, and no damper dips through
/// zero by rounding as the car leaves rest, so the exact integrator and RK45 at two tolerances
/// log the same number of events. (Before, the exact integrator split up to four pairs of the
/// full car, on slow crossings 1e-15 to 7e-13 s apart, and logged 2,088 or 2,089 events
/// against RK45's 2,086; and RK45 at 1e-12 logged a crossing and a crossing back in the half
/// car's first 4e-9 s, from a damper's rate of -1.9e-15 m/s^2 at rest: 2,087 against 2,085.)
#[test]
fn twin_dampers_cross_as_one_event_under_every_integrator() {
    use jounce::integrators::Method;
    use jounce::study::ModelSource;
    use jounce::study::ride::prepare;
    for car in ["half-car", "full-car"] {
        let model = ModelSource::preset(car).unwrap();
        let events = |method: Method| {
            let req = jounce::study::ride::RideRequest {
                method,
                ..iso_ride(1000.0, 1, None)
            };
            prepare(&model, &req).unwrap().run(None).unwrap().events
        };
        let exact = events(Method::Exact);
        for rtol in [1e-10, 1e-12] {
            let rk45 = events(Method::Rk45 {
                rtol,
                atol: rtol * 1e-2,
            });
            assert_eq!(exact, rk45, "{car}: exact against RK45 at rtol {rtol}");
        }
        assert!(exact > 1000, "{car}: {exact} events");
    }
}
