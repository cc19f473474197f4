//! Dormand–Prince 5(4): convergence order and agreement with an independent implementation.

use jounce::integrators::Dopri5;
use jounce::model::{Ode, State};
use jounce::{Ivp, SolveOptions, solve};

/// Logistic growth and a harmonic oscillator side by side; both have closed forms.
fn rhs(_t: f64, y: &State<3>) -> State<3> {
    State::<3>::new(y[0] * (1.0 - y[0]), y[2], -y[1])
}

fn exact(t: f64) -> State<3> {
    let y0: f64 = 0.1;
    State::<3>::new(
        1.0 / (1.0 + (1.0 / y0 - 1.0) * (-t).exp()),
        t.cos(),
        -t.sin(),
    )
}

/// Dopri5 at fixed steps h on [0, 4]: a tolerance so loose that every step is accepted, and
/// the step pinned by max_step = initial_step = h.
fn fixed_step_run(h: f64) -> jounce::Solution<(), 3> {
    let ivp = Ivp {
        t0: 0.0,
        t_end: 4.0,
        x0: exact(0.0),
        mode: (),
    };
    let mut d = Dopri5::new()
        .tolerances(0.5, 1.0)
        .max_step(h)
        .initial_step(h);
    solve(&Ode::new(rhs), &mut d, &ivp, &SolveOptions::default()).unwrap()
}

#[test]
fn observed_order_is_five() {
    let err = |h: f64| {
        let sol = fixed_step_run(h);
        assert_eq!(sol.stats.rejected_steps, 0);
        (sol.x_final - exact(4.0)).amax()
    };
    let hs = [0.2, 0.1, 0.05, 0.025];
    let errs: Vec<f64> = hs.iter().map(|&h| err(h)).collect();
    for k in 0..3 {
        let order = (errs[k] / errs[k + 1]).log2();
        println!(
            "h = {}: error {:e}, observed order {order:.3}",
            hs[k + 1],
            errs[k + 1]
        );
        // The asymptotic order of the 5th-order solution; the band allows for the
        // pre-asymptotic error constant at the coarsest step.
        assert!((4.6..5.4).contains(&order), "observed order {order}");
    }
}

#[test]
fn dense_output_is_fourth_order_accurate() {
    let worst = |h: f64| {
        let sol = fixed_step_run(h);
        (0..400)
            .map(|k| {
                let t = 0.01 * k as f64 + 0.003;
                (sol.eval(t).unwrap() - exact(t)).amax()
            })
            .fold(0.0, f64::max)
    };
    let (e1, e2) = (worst(0.1), worst(0.05));
    let order = (e1 / e2).log2();
    println!("dense output errors {e1:e}, {e2:e}: local order {order:.2}");
    // Hairer's continuous extension is of order 4 (local error O(h^5)).
    assert!(order > 4.5, "{order}");
}

struct VanDerPol;
impl ode_solvers::System<f64, ode_solvers::SVector<f64, 2>> for VanDerPol {
    fn system(
        &self,
        _t: f64,
        y: &ode_solvers::SVector<f64, 2>,
        dy: &mut ode_solvers::SVector<f64, 2>,
    ) {
        dy[0] = y[1];
        dy[1] = (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
}

#[test]
fn agrees_with_ode_solvers_dopri5() {
    let ode = Ode::new(|_t, y: &State<2>| State::<2>::new(y[1], (1.0 - y[0] * y[0]) * y[1] - y[0]));
    let ivp = Ivp {
        t0: 0.0,
        t_end: 10.0,
        x0: State::<2>::new(2.0, 0.0),
        mode: (),
    };
    // Reference: our own integrator at a tolerance 1000x tighter.
    let reference = solve(
        &ode,
        &mut Dopri5::new().tolerances(1e-13, 1e-13),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap()
    .x_final;
    let tol = 1e-10;
    let ours = solve(
        &ode,
        &mut Dopri5::new().tolerances(tol, tol),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap();
    let mut theirs = ode_solvers::Dopri5::new(VanDerPol, 0.0, 10.0, 10.0, ivp.x0, tol, tol);
    // Step-by-step output: with OutputType::Dense and a single output interval, ode_solvers
    // 0.6.2 returned a wildly wrong end value on this problem.
    theirs.set_output(ode_solvers::OutputType::Sparse);
    let stats = theirs.integrate().unwrap();
    let y_theirs = *theirs.y_out().last().unwrap();
    let e_ours = (ours.x_final - reference).amax();
    let e_theirs = (y_theirs - reference).amax();
    let diff = (ours.x_final - y_theirs).amax();
    println!(
        "ours: error {e_ours:e} with {} rhs evals; ode_solvers: error {e_theirs:e} with {} rhs evals; difference {diff:e}",
        ours.stats.rhs_evals, stats.num_eval
    );
    // Same method, same tolerance: both within 100 tol of the reference and of each other.
    assert!(e_ours < 100.0 * tol && e_theirs < 100.0 * tol && diff < 100.0 * tol);
    // Same controller family: the work differs by less than 30 %.
    let ratio = ours.stats.rhs_evals as f64 / stats.num_eval as f64;
    assert!((0.7..1.3).contains(&ratio), "rhs-eval ratio {ratio}");
}
