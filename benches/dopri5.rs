//! jounce's Dopri5 against ode_solvers' Dopri5 on a smooth problem at equal tolerance
//! (Van der Pol, mu = 1, 20 s, rtol = atol = 1e-10).
//!
//! `cargo bench --bench dopri5`

use criterion::{Criterion, criterion_group, criterion_main};
use jounce::integrators::Dopri5;
use jounce::model::{Ode, State};
use jounce::{Ivp, SolveOptions, solve};

struct VanDerPol;
impl ode_solvers::System<f64, State<2>> for VanDerPol {
    fn system(&self, _t: f64, y: &State<2>, dy: &mut State<2>) {
        dy[0] = y[1];
        dy[1] = (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
}

fn smooth(c: &mut Criterion) {
    let tol = 1e-10;
    let x0 = State::<2>::new(2.0, 0.0);
    let ode =
        Ode::new(|_t: f64, y: &State<2>| State::<2>::new(y[1], (1.0 - y[0] * y[0]) * y[1] - y[0]));
    let ivp = Ivp {
        t0: 0.0,
        t_end: 20.0,
        x0,
        mode: (),
    };
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let mut g = c.benchmark_group("van der pol 20 s, rtol 1e-10");
    g.bench_function("jounce dopri5", |b| {
        b.iter(|| solve(&ode, &mut Dopri5::new().tolerances(tol, tol), &ivp, &opts).unwrap())
    });
    g.bench_function("ode_solvers dopri5", |b| {
        b.iter(|| {
            let mut s = ode_solvers::Dopri5::new(VanDerPol, 0.0, 20.0, 20.0, x0, tol, tol);
            s.set_output(ode_solvers::OutputType::Sparse);
            s.integrate().unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, smooth);
criterion_main!(benches);
