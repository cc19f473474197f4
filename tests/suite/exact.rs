//! The exact integrator: closed forms per mode, the paper's Laplace route, Table 1, degenerate
//! cases, and the quarter car against Dopri5.

use jounce::exact::{Exact, Formulation, FormulationChoice, ModeSolution, ScanStep};
use jounce::integrators::Dopri5;
use jounce::model::{
    Direction, EventAction, ExpPolyTerm, Forcing, HybridSystem, LinearGuard, PiecewiseLinear,
    QuarterCarParams, State,
};
use jounce::paper::laplace::LaplaceMode;
use jounce::paper::{DamperMode, QuarterCar};
use jounce::paper::{characteristic_roots, quartic_roots};
use jounce::{Error, SolveOptions, solve};
use nalgebra::{DMatrix, DVector, SMatrix};

/// Table 1 of the paper, as printed: (mode, real, imaginary) with the printed decimals.
const TABLE1: [(DamperMode, &str, &str); 4] = [
    (DamperMode::Compression, "-0.88846740", "7.7499996"),
    (DamperMode::Compression, "-8.0316715", "69.315458"),
    (DamperMode::Rebound, "-5.6312991", "6.4808843"),
    (DamperMode::Rebound, "-38.986756", "49.996050"),
];

fn printed(x: f64, like: &str) -> String {
    let decimals = like.split('.').nth(1).map_or(0, str::len);
    format!("{x:.decimals$}")
}

#[test]
fn table1_all_printed_digits_both_routes() {
    let p = QuarterCarParams::paper();
    for (i, (mode, re, im)) in TABLE1.iter().enumerate() {
        // Route 1: the quartic of Eq. (5), factorised (Laplace route).
        let roots = characteristic_roots(&p, *mode);
        let r = roots[2 * (i % 2)];
        assert_eq!(printed(r.re, re), *re, "{mode:?} real part");
        assert_eq!(printed(r.im, im), *im, "{mode:?} imaginary part");
        // Route 2: eigenvalues of the state matrix (faer), as the exact integrator uses.
        let ms = ModeSolution::new(
            p.matrix(*mode),
            Forcing::none(),
            FormulationChoice::Auto,
            |_| 1e-3,
            "m",
        )
        .unwrap();
        let hit = ms
            .eigenvalues
            .iter()
            .any(|l| printed(l.re, re) == *re && printed(l.im, im) == *im);
        assert!(hit, "{mode:?}: eigenvalues {:?}", ms.eigenvalues);
        // The quadratic factors carry the same pair.
        let lm = LaplaceMode::new(&p, *mode, 1.0);
        let q = lm.factors[i % 2].roots()[0];
        assert!((q - r).norm() < 1e-12 * r.norm());
    }
    // The values as printed in the text do not reproduce Table 1 (see NOTES on the misprints).
    let printed_params = QuarterCarParams::paper_as_printed();
    let r = characteristic_roots(&printed_params, DamperMode::Compression);
    assert_ne!(printed(r[0].re, "-0.88846740"), "-0.88846740");
}

#[test]
fn quartic_roots_satisfy_the_polynomial() {
    let p = QuarterCarParams::paper().characteristic_polynomial(DamperMode::Rebound);
    for r in quartic_roots(&p) {
        let v = p
            .iter()
            .fold(nalgebra::Complex::new(0.0, 0.0), |acc, &c| acc * r + c);
        // |Delta(r)| relative to the size of its largest term.
        let scale = p
            .iter()
            .enumerate()
            .map(|(k, c)| c.abs() * r.norm().powi(4 - k as i32))
            .fold(0.0, f64::max);
        assert!(v.norm() < 1e-14 * scale, "{v}");
    }
}

#[test]
fn laplace_route_equals_modal_and_matrix_exponential() {
    let p = QuarterCarParams::paper();
    let omega = 2.0 * std::f64::consts::PI * 3.0;
    let car = QuarterCar::new(p, 3.0).unwrap();
    for mode in DamperMode::ALL {
        let lm = LaplaceMode::new(&p, mode, omega);
        let ms = ModeSolution::new(
            p.matrix(mode),
            car.forcing(mode),
            FormulationChoice::Modal,
            |_| 1e-3,
            "m",
        )
        .unwrap();
        let a = DMatrix::<f64>::from_fn(4, 4, |i, j| p.matrix(mode)[(i, j)]);
        for &t in &[0.001, 0.01, 0.1, 0.5] {
            // a_ij(t) of Eq. (8) against nalgebra's Pade matrix exponential.
            let phi = lm.transition(t);
            let e = (&a * t).exp();
            let d = (0..16).map(|k| (phi[k] - e[k]).abs()).fold(0.0, f64::max);
            assert!(d < 1e-12 * e.amax(), "{mode:?} t = {t}: {d:e}");
            // Eq. (11) with forcing against the modal closed form.
            let y0 = State::<4>::new(0.01, -0.3, 1.5, -2.0);
            let tau_in = 0.37;
            let yl = lm.eval(tau_in, &y0, t);
            let ym = ms.eval(tau_in, &y0, t);
            assert!(
                (yl - ym).amax() < 1e-12 * ym.amax(),
                "{mode:?} t = {t}: {yl:?} {ym:?}"
            );
        }
    }
}

/// Reference for `x' = A x + f(t)`: `exp(A t)(x0 - xp(0)) + xp(t)` with nalgebra's matrix
/// exponential and a particular solution from real linear solves.
/// Forcing: `b1 t^2 + b2 sin(w t) + b3 exp(s t)`.
struct Reference {
    a: DMatrix<f64>,
    b: [DVector<f64>; 3],
    w: f64,
    s: f64,
}

impl Reference {
    fn particular(&self, t: f64) -> DVector<f64> {
        let n = self.a.nrows();
        let ainv = self.a.clone().try_inverse().unwrap();
        // t^2 b1: xp = c2 t^2 + c1 t + c0 with A c2 = -b1, A c1 = 2 c2, A c0 = c1.
        let c2 = -(&ainv * &self.b[0]);
        let c1 = &ainv * (&c2 * 2.0);
        let c0 = &ainv * &c1;
        let poly = &c2 * (t * t) + &c1 * t + c0;
        // sin(w t) b2: xp = p cos + q sin with -w p = A q + b2 ... solve the 2n real system.
        let mut m = DMatrix::<f64>::zeros(2 * n, 2 * n);
        let id = DMatrix::<f64>::identity(n, n);
        // d/dt (p cos + q sin) = -w p sin + w q cos = A(p cos + q sin) + b2 sin
        // cos: w q = A p ; sin: -w p = A q + b2
        m.view_mut((0, 0), (n, n)).copy_from(&(-&self.a));
        m.view_mut((0, n), (n, n)).copy_from(&(&id * self.w));
        m.view_mut((n, 0), (n, n)).copy_from(&(&id * (-self.w)));
        m.view_mut((n, n), (n, n)).copy_from(&(-&self.a));
        let mut rhs = DVector::<f64>::zeros(2 * n);
        rhs.rows_mut(n, n).copy_from(&self.b[1]);
        let pq = m.lu().solve(&rhs).unwrap();
        let harm = pq.rows(0, n) * (self.w * t).cos() + pq.rows(n, n) * (self.w * t).sin();
        // exp(s t) b3: (s I - A) c = b3.
        let c = (&id * self.s - &self.a).lu().solve(&self.b[2]).unwrap();
        poly + harm + c * (self.s * t).exp()
    }

    fn solution(&self, x0: &DVector<f64>, t: f64) -> DVector<f64> {
        (&self.a * t).exp() * (x0 - self.particular(0.0)) + self.particular(t)
    }
}

#[test]
fn single_mode_harmonic_polynomial_exponential_forcing() {
    let a3 = SMatrix::<f64, 3, 3>::new(-0.5, 2.0, 0.0, -2.0, -0.5, 1.0, 0.3, 0.0, -3.0);
    let b = [
        State::<3>::new(1.0, 0.0, -0.5),
        State::<3>::new(0.0, 2.0, 1.0),
        State::<3>::new(0.5, 0.5, 0.0),
    ];
    let (w, s) = (3.0, -0.7);
    let forcing = Forcing::none()
        .with(ExpPolyTerm::constant(b[0]).times_t(2))
        .with(ExpPolyTerm::sin(w, b[1]))
        .with(ExpPolyTerm::constant(b[2]).times_exp(s));
    let reference = Reference {
        a: DMatrix::from_fn(3, 3, |i, j| a3[(i, j)]),
        b: b.map(|v| DVector::from_column_slice(v.as_slice())),
        w,
        s,
    };
    let x0 = State::<3>::new(1.0, -1.0, 0.5);
    let x0d = DVector::from_column_slice(x0.as_slice());
    for choice in [FormulationChoice::Modal, FormulationChoice::Augmented] {
        let ms = ModeSolution::new(a3, forcing.clone(), choice, |_| 0.01, "m").unwrap();
        for &t in &[0.05, 0.5, 1.5, 4.0] {
            let got = ms.eval(0.0, &x0, t);
            let want = reference.solution(&x0d, t);
            let err = (0..3).map(|i| (got[i] - want[i]).abs()).fold(0.0, f64::max);
            let scale = want.amax();
            println!("{choice:?} t = {t}: relative error {:e}", err / scale);
            assert!(err < 1e-12 * scale, "{choice:?} t = {t}: {got:?} vs {want}");
            // Splitting the time as t0 + s must give the same state.
            let split = ms.eval(t - 0.03, &ms.eval(0.0, &x0, t - 0.03), 0.03);
            assert!((split - got).amax() < 1e-12 * scale);
        }
        // One nominal step with the precomputed propagator.
        let step = ms.step_nominal(0.2, &x0);
        assert!((step - ms.eval(0.2, &x0, 0.01)).amax() < 1e-13);
    }
}

/// A single-mode linear system given by its matrix and forcing, guard `x[0]` (recorded only).
#[derive(Clone)]
struct Linear2 {
    a: SMatrix<f64, 2, 2>,
    f: Forcing<2>,
}
impl HybridSystem<2> for Linear2 {
    type Mode = ();
    fn flow(&self, _m: (), t: f64, x: &State<2>) -> State<2> {
        self.a * x + self.f.eval(t)
    }
}
impl PiecewiseLinear<2> for Linear2 {
    fn matrix(&self, _m: ()) -> SMatrix<f64, 2, 2> {
        self.a
    }
    fn forcing(&self, _m: ()) -> Forcing<2> {
        self.f.clone()
    }
    fn linear_guard(&self, _m: (), _g: usize) -> LinearGuard<2> {
        LinearGuard::component(0)
    }
}

fn check_degenerate(
    name: &str,
    sys: &Linear2,
    expect: Formulation,
    reference: impl Fn(f64) -> State<2>,
) {
    let ms = ModeSolution::new(
        sys.a,
        sys.f.clone(),
        FormulationChoice::Auto,
        |w| 0.3 / w.max(1.0),
        name,
    )
    .unwrap();
    assert_eq!(
        ms.formulation, expect,
        "{name}: condition {:e}",
        ms.condition
    );
    let x0 = reference(0.0);
    let ivp = jounce::Ivp {
        t0: 0.0,
        t_end: 20.0,
        x0,
        mode: (),
    };
    let sol = solve(sys, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..=40 {
        let t = 0.5 * k as f64;
        let want = reference(t);
        let got = sol.eval(t).unwrap();
        worst = worst.max((got - want).amax() / want.amax().max(1.0));
    }
    println!(
        "{name}: {:?}, condition {:e}, worst relative error {worst:e}",
        ms.formulation, ms.condition
    );
    // 20 s of restarts every scan step: allow for a few hundred roundings.
    assert!(worst < 1e-12, "{name}: {worst:e}");
}

#[test]
fn degenerate_cases_stay_exact() {
    let none = Forcing::<2>::none();
    // Defective (Jordan block, double eigenvalue -1), forced at w = 2:
    // x2 = e^{-t} x2(0) + particular ..., reference by the matrix exponential formula.
    let a = SMatrix::<f64, 2, 2>::new(-1.0, 1.0, 0.0, -1.0);
    let f = Forcing::none().with(ExpPolyTerm::sin(2.0, State::<2>::new(0.0, 1.0)));
    let refr = Reference {
        a: DMatrix::from_fn(2, 2, |i, j| a[(i, j)]),
        b: [
            DVector::zeros(2),
            DVector::from_column_slice(&[0.0, 1.0]),
            DVector::zeros(2),
        ],
        w: 2.0,
        s: -5.0,
    };
    let x0 = DVector::from_column_slice(&[1.0, 0.5]);
    check_degenerate(
        "jordan block",
        &Linear2 { a, f },
        Formulation::Augmented,
        |t| {
            let v = refr.solution(&x0, t);
            State::<2>::new(v[0], v[1])
        },
    );
    // Nearly repeated eigenvalues -1 +- 1e-7: ill-conditioned eigenvectors.
    let eps = 1e-14;
    let a = SMatrix::<f64, 2, 2>::new(-1.0, 1.0, eps, -1.0);
    let r = eps.sqrt();
    check_degenerate(
        "nearly repeated",
        &Linear2 { a, f: none.clone() },
        Formulation::Augmented,
        |t| {
            // exp(A t) = e^{-t} [[cosh(r t), sinh(r t)/r], [r sinh(r t), cosh(r t)]] applied to (1, 0.5)
            let (c, s) = ((r * t).cosh(), (r * t).sinh());
            let e = (-t).exp();
            State::<2>::new(e * (c + 0.5 * s / r), e * (r * s + 0.5 * c))
        },
    );
    // A zero eigenvalue (free integrator with damping): x' = v, v' = -2 v + sin t.
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, -2.0);
    let f = Forcing::none().with(ExpPolyTerm::sin(1.0, State::<2>::new(0.0, 1.0)));
    check_degenerate(
        "zero eigenvalue",
        &Linear2 { a, f },
        Formulation::Modal,
        |t| {
            // v = A e^{-2t} + (2 sin t - cos t)/5 with v(0) = 0 -> A = 1/5;
            // x = x0 + int v = 1 - e^{-2t}/10 + 1/10 + (-2 cos t - sin t)/5 + 2/5.
            let v = 0.2 * (-2.0 * t).exp() + (2.0 * t.sin() - t.cos()) / 5.0;
            let x = 1.0 + 0.1 * (1.0 - (-2.0 * t).exp()) + (2.0 - 2.0 * t.cos() - t.sin()) / 5.0;
            State::<2>::new(x, v)
        },
    );
    // Purely real roots (overdamped, -1 and -2), unforced.
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -2.0, -3.0);
    check_degenerate(
        "real roots",
        &Linear2 { a, f: none },
        Formulation::Modal,
        |t| {
            // x(0) = 1, v(0) = 0: x = 2 e^{-t} - e^{-2t}
            State::<2>::new(
                2.0 * (-t).exp() - (-2.0 * t).exp(),
                -2.0 * (-t).exp() + 2.0 * (-2.0 * t).exp(),
            )
        },
    );
    // Resonance: x'' + x = cos t from rest, x = (t/2) sin t (secular growth).
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0);
    let f = Forcing::none().with(ExpPolyTerm::cos(1.0, State::<2>::new(0.0, 1.0)));
    check_degenerate(
        "resonance",
        &Linear2 { a, f },
        Formulation::Augmented,
        |t| State::<2>::new(0.5 * t * t.sin(), 0.5 * (t.sin() + t * t.cos())),
    );
}

#[test]
fn quarter_car_switches_agree_with_dopri5() {
    for f in [1.0, 2.0, 5.0, 10.0, 15.0] {
        let car = QuarterCar::new(QuarterCarParams::paper(), f).unwrap();
        let ivp = car.ivp_from_rest(3.0);
        let ex = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
        let rk = solve(
            &car,
            &mut Dopri5::new().tolerances(1e-12, 1e-14),
            &ivp,
            &SolveOptions::default(),
        )
        .unwrap();
        assert_eq!(ex.events.len(), rk.events.len(), "{f} Hz");
        let dt = ex
            .events
            .iter()
            .zip(&rk.events)
            .map(|(a, b)| (a.t - b.t).abs())
            .fold(0.0, f64::max);
        let dx = (ex.x_final - rk.x_final).amax() / ex.x_final.amax();
        // The nominal scan step of the mode each switch was located in:
        // t_n = 0.1 pi / max(largest |lambda| of that mode, omega).
        let tn = |mode: DamperMode| {
            let w = characteristic_roots(&QuarterCarParams::paper(), mode)
                .iter()
                .map(|l| l.norm())
                .fold(car.omega(), f64::max);
            0.1 * std::f64::consts::PI / w
        };
        // The paper's criterion, 1e-15 t_n, or the spacing of f64 at the event's offset in
        // its step where that is wider (the certified scan's steps are up to 16 t_n long, and
        // 1e-15 t_n is below an ulp of offsets beyond about 0.6 t_n): the bracket is then two
        // adjacent doubles, the arithmetic floor.
        let floor = |e: &jounce::Event<DamperMode, 4>| {
            let ulp = e.offset.next_up() - e.offset;
            (1e-15 * tn(e.mode_before)).max(ulp)
        };
        let width = ex
            .events
            .iter()
            .map(|e| e.bracket_width / floor(e))
            .fold(0.0, f64::max);
        println!(
            "{f} Hz: {} switches, max |t_exact - t_dopri5| = {dt:e} s, final state rel. diff {dx:e}, widest bracket {width:.2} of max(1e-15 t_n, ulp)",
            ex.events.len(),
        );
        assert!(dt < 1e-9, "{f} Hz: {dt:e}");
        assert!(dx < 1e-8, "{f} Hz: {dx:e}");
        assert!(width <= 1.0, "{f} Hz: bracket {width:e} of its floor");
        // Modes alternate and agree with the sign of d2y2/dt2 (Eq. 12) after each switch.
        for e in &ex.events {
            assert_eq!(e.mode_after, e.mode_before.other());
            let acc = car.suspension_acceleration(e.mode_after, &e.state_after);
            match e.mode_after {
                DamperMode::Rebound => assert!(acc > 0.0),
                DamperMode::Compression => assert!(acc < 0.0),
            }
        }
    }
}

/// A model whose flow disagrees with its matrices.
struct Liar;
impl HybridSystem<2> for Liar {
    type Mode = ();
    fn flow(&self, _m: (), _t: f64, x: &State<2>) -> State<2> {
        State::<2>::new(x[1], -x[0] - 0.1 * x[1])
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(Direction::Either)
    }
    fn guard(&self, _m: (), _g: usize, _t: f64, x: &State<2>) -> f64 {
        x[0]
    }
    fn on_event(&self, _m: (), _g: usize, _t: f64, _x: &State<2>) -> EventAction<(), 2> {
        EventAction::Record
    }
}
impl PiecewiseLinear<2> for Liar {
    fn matrix(&self, _m: ()) -> SMatrix<f64, 2, 2> {
        SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0)
    }
    fn forcing(&self, _m: ()) -> Forcing<2> {
        Forcing::none()
    }
    fn linear_guard(&self, _m: (), _g: usize) -> LinearGuard<2> {
        LinearGuard::component(0)
    }
}

#[test]
fn inconsistent_model_is_refused() {
    let ivp = jounce::Ivp {
        t0: 0.0,
        t_end: 1.0,
        x0: State::<2>::new(1.0, 0.0),
        mode: (),
    };
    let err = solve(&Liar, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap_err();
    assert!(
        matches!(err, Error::InconsistentModel { what: "flow", .. }),
        "{err}"
    );
    let err = solve(
        &Liar,
        &mut Exact::new().scan_step(ScanStep::Fixed(-1.0)),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("scan_step"), "{err}");
}

/// The certified scan against the paper's fixed scan with the driver's generic detection (its
/// turning-point search from the analytic rate): the same switches over the 3 s of the
/// accuracy claim, where each is within 1e-14 s of Dopri5 at rtol 1e-12
/// (`quarter_car_switches_agree_with_dopri5`), so within 2e-14 s of each other (over 10 s the
/// two differ by up to 4e-14 s, about 20 ulps of t, less than either differs from Dopri5 at
/// rtol 1e-13); no step left uncertified, and fewer steps.
#[test]
fn certified_scan_agrees_with_the_paper_scan_in_fewer_steps() {
    for f in [1.0, 5.0, 20.0] {
        let car = QuarterCar::new(QuarterCarParams::paper(), f).unwrap();
        let ivp = car.ivp_from_rest(3.0);
        let mut cert = Exact::new();
        let a = solve(&car, &mut cert, &ivp, &SolveOptions::default()).unwrap();
        let b = solve(
            &car,
            &mut Exact::new().certified(false),
            &ivp,
            &SolveOptions::default(),
        )
        .unwrap();
        assert_eq!(a.events.len(), b.events.len(), "{f} Hz");
        let dt = a
            .events
            .iter()
            .zip(&b.events)
            .map(|(x, y)| (x.t - y.t).abs())
            .fold(0.0, f64::max);
        assert!(dt < 2e-14, "{f} Hz: {dt:e}");
        assert_eq!(cert.uncertified_steps(), 0, "{f} Hz");
        assert!(
            a.stats.accepted_steps * 2 < b.stats.accepted_steps,
            "{f} Hz: {} vs {}",
            a.stats.accepted_steps,
            b.stats.accepted_steps
        );
    }
}

/// Sampling a solution in order (`Solution::for_each_sorted`: each segment's points evaluated
/// together, the exact integrator rotating its exponentials from one point to the next)
/// against evaluating every point on its own (`eval`, `mode_at`: fresh exponentials): on a
/// fine uniform grid (runs of many points per step, so the periodic fresh start is crossed),
/// on a non-uniform one (the rotation's spacing is wrong for every point and a fresh
/// evaluation takes over), and on a grid with points exactly at the events; bad grids are
/// refused by name.
#[test]
fn sampling_in_order_agrees_with_pointwise_evaluation() {
    let car = QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
    let sol = solve(
        &car,
        &mut Exact::new(),
        &car.ivp_from_rest(3.0),
        &SolveOptions::default(),
    )
    .unwrap();
    let events: Vec<f64> = sol.event_times();
    assert!(events.len() > 8);
    let uniform: Vec<f64> = (0..=40_000).map(|i| 3.0 * i as f64 / 40_000.0).collect();
    let squares: Vec<f64> = (0..=5_000)
        .map(|i| 3.0 * (i as f64 / 5_000.0).powi(2))
        .collect();
    let mut at_events = uniform[..2000].to_vec();
    at_events.extend(events.iter().copied().filter(|&t| t > uniform[1999]));
    let scale = uniform
        .iter()
        .map(|&t| sol.eval(t).unwrap().amax())
        .fold(0.0, f64::max);
    for (name, grid) in [
        ("uniform", &uniform),
        ("squares", &squares),
        ("events", &at_events),
    ] {
        let mut worst: f64 = 0.0;
        let mut n = 0;
        sol.for_each_sorted(grid, |t, mode, x| {
            assert_eq!(mode, sol.mode_at(t).unwrap(), "{name}: mode at {t}");
            worst = worst.max((x - sol.eval(t).unwrap()).amax());
            n += 1;
        })
        .unwrap();
        assert_eq!(n, grid.len(), "{name}");
        assert!(worst <= 1e-14 * scale, "{name}: {worst:e} of {scale:e}");
    }
    let none: Vec<f64> = Vec::new();
    sol.for_each_sorted(&none, |_, _, _| panic!("no point"))
        .unwrap();
    let err = sol
        .for_each_sorted(&[1.0, 0.5], |_, _, _| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("grid"), "{err}");
    let err = sol
        .for_each_sorted(&[1.0, 4.0], |_, _, _| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("outside the solved time span"), "{err}");
}

/// Refinement work per switch on workload W (the paper's car from rest, 30 s at 1 to 20 Hz):
/// each switch is refined by safeguarded Halley iteration on the closed form, stopped on a
/// predicted error far below the time tolerance and settled on the system's guard. The issue
/// asks for 2-3 closed-form evaluations per switch; the mean must stay at most 3 (2.6 when
/// written; Newton iteration with a probe to confirm convergence took 4.1). Every switch is
/// also checked against an independent root of the guard, found by bisection on the state
/// from the mode's own closed form (`ModeSolution::eval`, not the scan's modal shifts): the
/// reported instant within 4 ulps of t of it (2 when written).
#[test]
fn each_switch_costs_at_most_three_closed_form_evaluations() {
    let (mut evals, mut switches) = (0, 0);
    for f in [1.0, 2.0, 5.0, 10.0, 20.0] {
        let car = QuarterCar::new(QuarterCarParams::paper(), f).unwrap();
        let ivp = car.ivp_from_rest(30.0);
        let mut ex = Exact::new();
        let sol = solve(&car, &mut ex, &ivp, &SolveOptions::default()).unwrap();
        evals += sol.stats.root_evals;
        switches += sol.events.len();
        for (i, e) in sol.events.iter().enumerate() {
            // The mode's closed form from where it began: the previous switch's state after.
            let (t_a, x_a) = match i {
                0 => (ivp.t0, ivp.x0),
                _ => (sol.events[i - 1].t, sol.events[i - 1].state_after),
            };
            let ms = ex.mode_solution(&car, e.mode_before).unwrap();
            let g = |t: f64| ms.eval(t_a, &x_a, t - t_a)[3];
            let (mut lo, mut hi) = (e.t - 1e-7, e.t + 1e-7);
            let pre = g(lo).signum();
            assert_ne!(pre, g(hi).signum(), "{f} Hz, t = {}", e.t);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if g(mid).signum() == pre {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let ulp = f64::EPSILON * e.t;
            assert!(
                (e.t - hi).abs() <= 4.0 * ulp,
                "{f} Hz: switch at {} vs bisection {} ({:.1} ulps)",
                e.t,
                hi,
                (e.t - hi) / ulp
            );
        }
    }
    assert_eq!(switches, 2280);
    let mean = evals as f64 / switches as f64;
    assert!(
        mean <= 3.0,
        "{evals} root evaluations for {switches} switches: {mean:.2} each"
    );
}

/// The modal form's propagator over a nominal scan step is taken on the first nominal step,
/// not when the mode is prepared (a certified mode, or one under a road, never takes it). A
/// growing mode whose `exp(A h)` overflows at a scan step of 1 s runs for 0.5 s under both
/// scans (checked against the closed form `x0 exp(lambda t)`; before, both failed when the
/// mode was prepared), and over 1.5 s the uncertified scan fails with the propagator's error
/// on its first nominal step.
#[test]
fn the_nominal_propagator_is_taken_on_the_first_nominal_step() {
    let sys = Linear2 {
        a: SMatrix::<f64, 2, 2>::new(800.0, 0.0, 0.0, -1.0),
        f: Forcing::none(),
    };
    let ivp = |t_end: f64| jounce::Ivp {
        t0: 0.0,
        t_end,
        x0: State::<2>::new(1e-300, 1.0),
        mode: (),
    };
    let scan = ScanStep::Fixed(1.0);
    for certified in [true, false] {
        let mut exact = Exact::new().scan_step(scan).certified(certified);
        let sol = solve(&sys, &mut exact, &ivp(0.5), &SolveOptions::default()).unwrap();
        let x = sol.eval(0.5).unwrap();
        let want = [1e-300 * (800.0f64 * 0.5).exp(), (-0.5f64).exp()];
        for i in 0..2 {
            let rel = (x[i] - want[i]).abs() / want[i];
            assert!(
                rel < 1e-12,
                "certified {certified}, state {i}: {} against {}: {rel:e}",
                x[i],
                want[i]
            );
        }
    }
    let err = solve(
        &sys,
        &mut Exact::new().scan_step(scan).certified(false),
        &ivp(1.5),
        &SolveOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, Error::LinearAlgebra { what, .. } if what.contains("overflows")),
        "{err}"
    );
}
