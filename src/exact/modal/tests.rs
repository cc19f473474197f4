use super::*;

fn prepare(a: SMatrix<f64, 2, 2>, forcing: Forcing<2>) -> Result<ModeSolution<2>> {
    ModeSolution::new(a, forcing, FormulationChoice::Auto, |w| 1.0 / w, "m")
}

/// The certificate of a mode with a piecewise-polynomial forcing: a damped oscillator
/// driven through its spring and damper by a cubic-spline road `r` (and a constant load),
/// watched by `x - r(t) - c` (the road in the guard too) and by `v`. From random states at
/// random times, near tangencies included, every certified stretch holds at most one sign
/// change of each guard by an independent dense count on the closed form; nearly every
/// start is certified, over stretches that are not negligible.
#[test]
fn input_certificates_hold_at_most_one_root() {
    use crate::model::Profile;
    let (w, zeta) = (40.0, 0.1);
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, -2.0 * zeta * w);
    let mut seed = 0x9e37_79b9_u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let knots: Vec<f64> = (0..=60).map(|i| i as f64 * 0.05).collect();
    let heights: Vec<f64> = knots.iter().map(|_| 0.2 * (rnd() - 0.5)).collect();
    let road = Arc::new(Profile::cubic(&knots, &heights).unwrap());
    let forcing = Forcing::<2>::none()
        .with_input(road.clone(), 0, State::<2>::new(0.0, w * w))
        .with_input(road.clone(), 1, State::<2>::new(0.0, 2.0 * zeta * w))
        .with(crate::model::ExpPolyTerm::constant(State::<2>::new(
            0.0, -9.81,
        )));
    let ms = prepare(a, forcing).unwrap();
    let mut ga = LinearGuard::affine(State::<2>::new(1.0, 0.0), 0.004);
    ga.time = Forcing::none().with_input(road.clone(), 0, State::<1>::new(-1.0));
    let guards = vec![(0, ga.clone()), (1, LinearGuard::component(1))];
    let cert = ms.input_cert(&guards).expect("modal with input");
    let guard_at = |id: usize, t: f64, x: &State<2>| {
        if id == 0 { ga.eval(t, x) } else { x[1] }
    };
    let rate = |t0: f64, x0: State<2>, id: usize, s: f64| {
        let t = t0 + s;
        let x = ms.eval(t0, &x0, s);
        let dx = ms.derivative(t, &x);
        let ddx = a * dx + ms.forcing().derivative_value(t);
        if id == 0 {
            (
                dx[0] - road.derivative(1, t),
                ddx[0] - road.derivative(2, t),
            )
        } else {
            (dx[1], ddx[1])
        }
    };
    let (mut certified, mut total_len) = (0, 0.0);
    let trials = 300;
    for trial in 0..trials {
        let t0 = 0.1 + 2.7 * rnd();
        // Up to the next knot (a third of a period at most; longer than the nominal
        // step, so that the bounds on the higher derivatives matter).
        let h = road.next_knot(t0).unwrap() - t0;
        // Random states, a third of them put on a tangency of one guard (value and rate
        // near zero) at t0.
        let mut x0 = State::<2>::new(0.001 * (rnd() - 0.5), 0.03 * (rnd() - 0.5));
        if trial % 3 == 0 {
            x0[0] = road.value(t0) - 0.004 + 1e-7 * (rnd() - 0.5);
            x0[1] = road.derivative(1, t0) + 1e-5 * (rnd() - 0.5);
        } else if trial % 3 == 1 {
            x0[1] = 1e-6 * (rnd() - 0.5);
        }
        let (len, ok) = cert.certified_length(t0, &x0, h, |id, s| rate(t0, x0, id, s));
        if !ok {
            continue;
        }
        certified += 1;
        total_len += len / h;
        for id in 0..2 {
            let n = 4000;
            let mut prev = guard_at(id, t0, &x0);
            let mut changes = 0;
            for i in 1..=n {
                let s = len * i as f64 / n as f64;
                let v = guard_at(id, t0 + s, &ms.eval(t0, &x0, s));
                if v != 0.0 && prev != 0.0 && v.signum() != prev.signum() {
                    changes += 1;
                }
                if v != 0.0 {
                    prev = v;
                }
            }
            assert!(
                changes <= 1,
                "trial {trial}, guard {id}: {changes} roots in {len}"
            );
        }
    }
    assert!(
        certified >= trials * 9 / 10,
        "{certified} of {trials} certified"
    );
    assert!(
        total_len / certified as f64 > 0.05,
        "{}",
        total_len / certified as f64
    );
}

/// The eigendecomposition cache: a mode prepared with it evaluates bit for bit as one
/// prepared without; a failed matrix (non-finite) is an error with or without it and is
/// not kept; more distinct matrices than the capacity leave it at the capacity.
#[test]
fn the_eigen_cache_is_bounded_and_changes_no_bit() {
    let cache = EigenCache::new();
    let forcing = Forcing::<2>::default();
    let m = |k: usize| SMatrix::<f64, 2, 2>::new(0.0, 1.0, -(1.0 + k as f64), -0.3);
    for k in 0..EigenCache::CAPACITY + 10 {
        let scan = |w: f64| 1.0 / w;
        let a = ModeSolution::with_cache(
            m(k),
            forcing.clone(),
            FormulationChoice::Auto,
            scan,
            "m",
            Some(&cache),
        )
        .unwrap();
        let b = prepare(m(k), forcing.clone()).unwrap();
        let x0 = State::<2>::new(0.3, -0.7);
        for s in [0.0, 0.37, 1.9] {
            assert_eq!(
                a.eval(0.0, &x0, s),
                b.eval(0.0, &x0, s),
                "matrix {k}, s = {s}"
            );
        }
    }
    assert_eq!(cache.len(), EigenCache::CAPACITY);
    // Held matrices are found again (the same bits), not added twice.
    let again = ModeSolution::with_cache(
        m(3),
        forcing.clone(),
        FormulationChoice::Auto,
        |w| 1.0 / w,
        "m",
        Some(&cache),
    )
    .unwrap();
    assert_eq!(
        again.eval(0.0, &State::<2>::new(1.0, 0.0), 0.5),
        prepare(m(3), forcing.clone())
            .unwrap()
            .eval(0.0, &State::<2>::new(1.0, 0.0), 0.5)
    );
    assert_eq!(cache.len(), EigenCache::CAPACITY);
    let small = EigenCache::new();
    let bad = SMatrix::<f64, 2, 2>::new(f64::NAN, 1.0, 0.0, 0.0);
    assert!(
        ModeSolution::with_cache(
            bad,
            forcing,
            FormulationChoice::Auto,
            |w| 1.0 / w,
            "m",
            Some(&small)
        )
        .is_err()
    );
    assert!(small.is_empty());
}

/// Two masses joined by a spring and a damper in free fall (a wheel in the air under its
/// body): a defective double eigenvalue 0 with gravity resonant with it, so the augmented
/// form. Evaluations inside steps from the per-step grid (Taylor series from the grid
/// point below) against an independent closed form: the centre of mass falls on a
/// parabola and the stroke is a damped oscillator.
#[test]
fn augmented_evaluations_inside_a_step_match_the_free_fall_closed_form() {
    let (m1, m2, k, c, g) = (400.0, 40.0, 2.0e4, 1.5e3, 9.81);
    #[rustfmt::skip]
    let a = SMatrix::<f64, 4, 4>::new(
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -k / m1, k / m1, -c / m1, c / m1,
        k / m2, -k / m2, c / m2, -c / m2,
    );
    let forcing = Forcing::none().with(crate::model::ExpPolyTerm::constant(State::<4>::new(
        0.0, 0.0, -g, -g,
    )));
    let ms = ModeSolution::new(
        a,
        forcing,
        FormulationChoice::Auto,
        |w| 0.1 * std::f64::consts::PI / w,
        "air",
    )
    .expect("prepared");
    assert_eq!(ms.formulation, Formulation::Augmented);
    let (mt, mu) = (m1 + m2, m1 * m2 / (m1 + m2));
    let (w0, zeta) = ((k / mu).sqrt(), c / (2.0 * (k * mu).sqrt()));
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let x0 = State::<4>::new(0.31, 0.02, -0.7, 1.9);
    let closed = |t: f64| {
        let (zc0, vc0) = (
            (m1 * x0[0] + m2 * x0[1]) / mt,
            (m1 * x0[2] + m2 * x0[3]) / mt,
        );
        let (d0, dd0) = (x0[0] - x0[1], x0[2] - x0[3]);
        let zc = zc0 + vc0 * t - 0.5 * g * t * t;
        let d = (-zeta * w0 * t).exp()
            * (d0 * (wd * t).cos() + (dd0 + zeta * w0 * d0) / wd * (wd * t).sin());
        [zc + m2 / mt * d, zc - m1 / mt * d]
    };
    let mut worst: f64 = 0.0;
    for (t0, h) in [
        (0.0, ms.h_nominal),
        (0.0, 0.37 * ms.h_nominal),
        (0.0, 3.0 * ms.h_nominal),
    ] {
        // (The step starts at t0 = 0 so that the closed form's time is the offset.)
        let cache = ms.step_cache(t0, &x0, h).expect("a grid");
        for i in 0..=97 {
            let s = h * i as f64 / 97.0;
            let x = ms.eval_cached(&cache, t0, s);
            let [z1, z2] = closed(s);
            worst = worst.max((x[0] - z1).abs().max((x[1] - z2).abs()));
            // Against the fresh matrix exponential.
            let e = ms.eval(t0, &x0, s);
            assert!(
                (x - e).amax() <= 1e-14 * (1.0 + e.amax()),
                "{s}: {x} vs {e}"
            );
        }
    }
    println!("augmented grid against the free-fall closed form: {worst:e} m");
    assert!(
        worst <= 1e-14,
        "worst deviation from the closed form {worst:e} m"
    );
    // A step too long for the grid falls back to the matrix exponential.
    assert!(ms.step_cache(0.0, &x0, 1e9 * ms.h_nominal).is_none());
}

/// Non-finite input is refused up front: it once sent nalgebra's unbounded Schur
/// iteration (the fallback when faer fails) into an endless loop.
#[test]
fn non_finite_or_oversized_input_is_an_error_not_a_hang() {
    for bad in [f64::INFINITY, f64::NAN, f64::NEG_INFINITY] {
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, bad, -1.0);
        let e = prepare(a, Forcing::none()).expect_err("refused");
        assert!(e.to_string().contains("non-finite"), "{e}");
    }
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, -1.0);
    let mut f = Forcing::none().with(crate::model::ExpPolyTerm::sin(
        2.0,
        State::<2>::new(0.0, 1.0),
    ));
    f.terms[0].power = MAX_FORCING_POWER + 1;
    let e = prepare(a, f).expect_err("refused");
    assert!(e.to_string().contains("MAX_FORCING_POWER"), "{e}");
    // The good matrix itself is accepted.
    assert!(prepare(a, Forcing::none()).is_ok());
}

/// A quarter car (4 states) driven by a cubic-spline road through its tyre's spring and
/// damper, with gravity: three forcing directions, fewer than the states, so that a road
/// step takes `Psi_j(h) d` and the modal cache `V^-1 d` (precomputed once per mode). Steps of
/// the precomputed lengths and readings inside them agree with the matrix exponential of the
/// augmented system at the step's or the reading's own length (an independent code path,
/// itself within 5e-15 of RK4 at 1e-7 s steps) to rounding: on a soft tyre, whose eigenvalues all take the phi functions inside a step,
/// and on a stiff one, whose wheel hop (about 1,000 rad/s) takes the polynomial particular
/// solution.
///
/// Also late in a run (from 1,000 s, where an ulp of the time is 1.1e-13 s), where the steps
/// between knots and the offsets of grid rows differ from the precomputed lengths by ulps of
/// the time: the state is moved on along the flow by the difference. Without the move, a
/// soft tyre's steps were 9.2e-11 off there, its grid rows 1.0e-11 and the augmented form's
/// readings over a step (its input part matched) 7.2e-11, against a bound of 5.3e-14.
#[test]
fn a_road_step_on_the_forcings_directions_matches_the_augmented_exponential() {
    for t_start in [0.0, 1000.0] {
        for kt in [2.0e5, 4.0e7] {
            road_step_against_the_augmented_exponential(kt, t_start);
        }
    }
}

fn road_step_against_the_augmented_exponential(kt: f64, t_start: f64) {
    use crate::exact::profile_response::LEARN_AFTER;
    use crate::model::Profile;
    let (ms_, mu, ks, cs, ct) = (400.0, 40.0, 2.0e4, 1.5e3, 200.0);
    #[rustfmt::skip]
    let a = SMatrix::<f64, 4, 4>::from_row_slice(&[
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -ks / ms_, ks / ms_, -cs / ms_, cs / ms_,
        ks / mu, -(ks + kt) / mu, cs / mu, -(cs + ct) / mu,
    ]);
    let knots: Vec<f64> = (0..=200).map(|i| t_start + i as f64 * 0.0025).collect();
    let heights: Vec<f64> = (0..=200)
        .map(|i| 0.01 * (0.37 * i as f64).sin() + 0.004 * (1.3 * i as f64).cos())
        .collect();
    let road = Arc::new(Profile::cubic(&knots, &heights).unwrap());
    let forcing = Forcing::<4>::none()
        .with_input(road.clone(), 0, State::<4>::new(0.0, 0.0, 0.0, kt / mu))
        .with_input(road.clone(), 1, State::<4>::new(0.0, 0.0, 0.0, ct / mu))
        .with(crate::model::ExpPolyTerm::constant(State::<4>::new(
            0.0, 0.0, -9.81, -9.81,
        )));
    // (a nominal step longer than the knots' spacing: the knots bound the steps)
    let scan = |w: f64| 4.0 / w;
    let modal = ModeSolution::new(a, forcing.clone(), FormulationChoice::Modal, scan, "m").unwrap();
    let aug =
        ModeSolution::new(a, forcing.clone(), FormulationChoice::Augmented, scan, "m").unwrap();
    let inp = modal.input.as_ref().unwrap();
    // the reference: `exp(A s) x0` and the block exponential of `[[A, H], [0, J]] s` at the
    // offset itself (no precomputed propagator)
    let reference = |t0: f64, x: &State<4>, s: f64| {
        let e = crate::exact::matrix::expm(&DMatrix::from_fn(4, 4, |i, j| a[(i, j)] * s));
        let free = e * DVector::from_column_slice(x.as_slice());
        State::<4>::from_fn(|i, _| free[i])
            + InputForm::augmented_response(&a, &inp.taylor(&forcing, t0), s)
    };
    assert_eq!(inp.directions().map(<[_]>::len), Some(3));
    assert_eq!(modal.modal_dirs.len(), 3);
    let poly = modal.phi_response.iter().filter(|p| !**p).count();
    assert_eq!(poly, if kt > 1e6 { 2 } else { 0 }, "{kt}");
    let h = 0.0025;
    assert_eq!(
        inp.matched(h, t_start + 1.0).map(|p| p.psi_dirs.len()),
        Some(3)
    );
    let mut x = State::<4>::new(-0.01, -0.002, 0.05, -0.3);
    let rel = |p: &State<4>, q: &State<4>| (p - q).amax() / q.amax();
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..120 {
        // (the knots' times as the road gives them: steps a few ulps of the time off `h`)
        let (t0, hk) = (knots[k], knots[k + 1] - knots[k]);
        // the step's cache, whose phi responses are power series over the step
        let cache = modal.step_cache(t0, &x, hk).expect("the modal form");
        assert_eq!(cache.series.is_some(), poly < 4, "{kt}");
        let x1 = modal
            .step_precomputed(t0, &x, hk)
            .expect("a precomputed length");
        let want = reference(t0, &x, hk);
        worst.0 = worst.0.max(rel(&x1, &want));
        // the augmented form's reading over the step: its input part by the matched
        // propagators, moved on
        worst.3 = worst.3.max(rel(&aug.eval(t0, &x, hk), &want));
        for nominal in [0.3e-3, 1.1e-3, 2.2e-3] {
            // a grid row's offset: its time less the step's start
            let s = (t0 + nominal) - t0;
            let want = reference(t0, &x, s);
            worst.1 = worst.1.max(rel(&modal.eval(t0, &x, s), &want));
            worst.1 = worst.1.max(rel(&modal.eval_cached(&cache, t0, s), &want));
            // grid rows at offsets that recur from knot to knot: by learnt propagators from
            // the 32nd reading on, between readings at offsets met once (after an event)
            let row = modal.read_recurring(t0, &x, s);
            assert_eq!(row.is_some(), k + 1 >= LEARN_AFTER as usize, "{kt}, {k}");
            if let Some(row) = row {
                worst.2 = worst.2.max(rel(&row, &want));
            }
            let once = 1.037e-4 + 1e-6 * (3 * k) as f64 + nominal;
            assert!(modal.read_recurring(t0, &x, once).is_none());
        }
        // the knots' spacing is precomputed: read from the first
        assert!(modal.read_recurring(t0, &x, hk).is_some());
        // rows of a 1 ms grid, whose times and the knots' round apart: their offsets (0.5,
        // 1, 1.5 and 2 ms, met every other step) differ by ulps of the time from those
        // learnt
        let first = (((t0 - t_start) / 1e-3).ceil() as usize).max(1);
        for j in first.. {
            let g = t_start + j as f64 * 1e-3;
            if g >= t0 + hk {
                break;
            }
            // (a row on the knot, at an offset of an ulp or none, is read from the step's
            // start)
            if g - t0 < 1e-9 {
                continue;
            }
            let row = modal.read_recurring(t0, &x, g - t0);
            assert!(row.is_some() || k < 2 * LEARN_AFTER as usize + 2, "{k}");
            if let Some(row) = row {
                worst.2 = worst.2.max(rel(&row, &reference(t0, &x, g - t0)));
            }
        }
        x = x1;
    }
    assert_eq!(modal.recurring.learnt(), 7);
    // Rounding grows with `|A h|` (the stiff tyre's is 2,500). The soft tyre's bound is
    // 4.8e-14: its readings from the polynomial particular solution, which its eigenvalues
    // took below `|lambda| h_nominal = 1e-3` before, were 1.3e-11 off (the coefficients, up
    // to `6 G_3 / lambda^4`, cancel against the homogeneous part).
    let bound = 16.0 * f64::EPSILON * (1.0 + a.abs().row_sum().max() * h);
    assert!(
        worst.0 < bound && worst.1 < bound && worst.2 < bound && worst.3 < bound,
        "{kt}, from {t_start} s: {worst:?} > {bound:.1e}"
    );
}

/// A step's modal coordinates as power series in the offset ([`PhiSeries`]) agree with the
/// closed form, the exponential of the free part and the phi functions (themselves checked
/// against 40-digit values) of the forced one, to a few ulps of their terms, for `|lambda| h`
/// from 0 to 2, free and with each power of the input alone and together; a conjugate
/// partner's reading is the conjugate of its partner's.
#[test]
fn phi_series_over_a_step_match_the_phi_functions() {
    use crate::exact::profile_response::InputForm;
    let h = 2.5e-3;
    for zh in [0.0, 1e-3, 0.1, 0.7, 1.0, 2.0] {
        let r = zh / h;
        let l = Complex64::new(-0.3 * r, 0.95 * r);
        let lambda = SVector::<Complex64, 3>::new(l, l.conj(), Complex64::new(-r, 0.0));
        let conj_of = [usize::MAX, 0, usize::MAX];
        let z0 = SVector::<Complex64, 3>::new(
            Complex64::new(0.3, -1.2),
            Complex64::new(0.3, 1.2),
            Complex64::new(-0.8, 0.0),
        );
        let cases = [
            ([false; 4], z0),
            (
                [true, false, false, false],
                SVector::<Complex64, 3>::zeros(),
            ),
            (
                [false, false, false, true],
                SVector::<Complex64, 3>::zeros(),
            ),
            ([true; 4], z0),
        ];
        for (powers, z) in cases {
            let mut gm = [SVector::<Complex64, 3>::zeros(); 4];
            for (j, g) in gm.iter_mut().enumerate() {
                if powers[j] {
                    let v = Complex64::new(0.7 + j as f64, -0.2 * j as f64) * 10f64.powi(j as i32);
                    *g = SVector::<Complex64, 3>::new(v, v.conj(), v * 0.5);
                }
            }
            let ser = PhiSeries::new(&lambda, &conj_of, &[true; 3], &z, &gm, h).expect("a series");
            assert!(
                ser.at
                    .iter()
                    .all(|&(_, n)| (n as usize) <= MAX_SERIES_TERMS)
            );
            for s in [1e-7, 3e-4, 1.1e-3, 2.2e-3, h] {
                let e = lambda.map(|l| (l * s).exp());
                let want = z.component_mul(&e)
                    + InputForm::modal_coordinates(&lambda, &conj_of, &e, &gm, s);
                let got = ser.eval(&conj_of, s);
                for k in 0..3 {
                    // the size of the terms: the free part's and each power's own
                    let scale: f64 = (0..4)
                        .map(|j| gm[j][k].norm() * s.powi(j as i32 + 1))
                        .sum::<f64>()
                        .max(z[k].norm())
                        * (zh + 1.0).exp();
                    let err = (got[k] - want[k]).norm();
                    assert!(
                        err <= 8.0 * f64::EPSILON * scale,
                        "|lambda h| {zh}, s {s}, {powers:?}, k {k}: {err:.2e} of {scale:.2e}"
                    );
                }
                assert_eq!(got[1], got[0].conj());
                assert!(ser.covers(&conj_of, 1) && ser.covers(&conj_of, 2));
            }
        }
    }
    // beyond the terms allowed, no series (the phi functions then serve)
    assert_eq!(series_terms(0.0), Some(4));
    assert!(series_terms(2.0).is_some() && series_terms(8.0).is_none());
}
