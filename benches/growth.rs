//! Growth of the cost with the state size: a chain of `n` masses (2 to 16 of them, 4 to 32
//! states) on a tyre spring over the road, joined by springs and dampers, the top damper
//! two-slope (so the run switches), exact against Dopri5 (rtol 1e-10, atol 1e-12), side by
//! side: 10 s of harmonic road (1.5 Hz, 0.02 m) and 200 m of ISO 8608 class C at 20 m/s (a
//! linear-interpolated profile every 0.05 m: a knot every 2.5 ms). The chain is a mode table
//! written here, the same for every size, so the sizes differ in nothing but the state.
//!
//! Each size is run `ROUNDS` times, exact and Dopri5 alternately, and the least wall time of
//! each is kept; the report gives the cost per simulated second, the ratio, and the exponent
//! `p` of `cost ~ states^p` fitted by least squares on the log-log points (all sizes, and
//! 8 to 32 states).
//!
//! `cargo bench --bench growth`

use std::sync::Arc;
use std::time::Instant;

use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::declared::{Declared, GuardSpec, ModeSpec, ModeTable, Transition};
use jounce::model::iso8608::{HarmonicProfile, Iso8608Class};
use jounce::model::{Direction, ExpPolyTerm, Forcing, LinearGuard, Profile, State};
use jounce::nalgebra::SMatrix;
use jounce::{Ivp, SolveOptions, solve};

/// Timed runs of each integrator per size (the least is kept).
const ROUNDS: usize = 5;

/// Simulated seconds.
const T_END: f64 = 10.0;

/// The road under the tyre.
#[derive(Clone)]
enum Input {
    /// `0.02 sin(2 pi 1.5 t)` m.
    Harmonic,
    /// A profile in time.
    Profile(Arc<Profile>),
}

/// The chain of `N / 2` masses: the wheel (40 kg, tyre 190 kN/m to the road) at the bottom,
/// bodies of 100 kg above it joined by 30 kN/m springs and 1500 N s/m dampers; the top damper
/// 3000 N s/m in compression and 1000 N s/m in rebound. State: positions, then velocities.
fn chain<const N: usize>(input: &Input) -> Declared<ModeTable<N>, N> {
    let n = N / 2;
    let (m_wheel, m_body, k_tyre, k, c) = (40.0, 100.0, 190e3, 30e3, 1500.0);
    let mass = |i: usize| if i == 0 { m_wheel } else { m_body };
    let matrix = |c_top: f64| {
        let mut a = SMatrix::<f64, N, N>::zeros();
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        a[(n, 0)] -= k_tyre / m_wheel;
        for i in 0..n - 1 {
            let ci = if i == n - 2 { c_top } else { c };
            // the spring and damper between mass i and mass i + 1
            for (p, q) in [(i, i + 1), (i + 1, i)] {
                a[(n + p, p)] -= k / mass(p);
                a[(n + p, q)] += k / mass(p);
                a[(n + p, n + p)] -= ci / mass(p);
                a[(n + p, n + q)] += ci / mass(p);
            }
        }
        a
    };
    let mut tyre = State::<N>::zeros();
    tyre[n] = k_tyre / m_wheel;
    let forcing = match input {
        Input::Harmonic => Forcing::none().with(ExpPolyTerm::sin(
            2.0 * std::f64::consts::PI * 1.5,
            tyre * 0.02,
        )),
        Input::Profile(p) => Forcing::none().with_input(p.clone(), 0, tyre),
    };
    // the top damper's rate: v_top - v_below
    let mut rate = State::<N>::zeros();
    rate[N - 1] = 1.0;
    rate[N - 2] = -1.0;
    let watch = |direction, to| GuardSpec {
        guard: LinearGuard::affine(rate, 0.0),
        direction,
        action: Transition::to(to),
    };
    let modes = vec![
        (
            "compression".into(),
            ModeSpec::new(matrix(3000.0), forcing.clone()).guard(0, watch(Direction::Rising, 1)),
        ),
        (
            "rebound".into(),
            ModeSpec::new(matrix(1000.0), forcing).guard(0, watch(Direction::Falling, 0)),
        ),
    ];
    Declared::new(ModeTable::new(modes, vec!["top damper".into()]).unwrap()).unwrap()
}

/// One size's least wall times \[s\] of the exact and the Dopri5 run, and the exact run's
/// events and steps.
fn time<const N: usize>(input: &Input) -> (f64, f64, usize, usize) {
    let sys = chain::<N>(input);
    // the top mass moving up at 0.05 m/s (in rebound): from rest, the top damper's rate
    // would leave zero at an order beyond the start rule's 12 in the longer chains
    let mut x0 = State::<N>::zeros();
    x0[N - 1] = 0.05;
    let ivp = Ivp {
        t0: 0.0,
        t_end: T_END,
        x0,
        mode: 1,
    };
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let (mut exact, mut dopri) = (f64::INFINITY, f64::INFINITY);
    let (mut events, mut steps) = (0, 0);
    for _ in 0..ROUNDS {
        let t = Instant::now();
        let sol = solve(&sys, &mut Exact::new(), &ivp, &opts).unwrap();
        exact = exact.min(t.elapsed().as_secs_f64());
        (events, steps) = (sol.events.len(), sol.stats.accepted_steps);
        let t = Instant::now();
        let d = solve(
            &sys,
            &mut Dopri5::new().tolerances(1e-10, 1e-12),
            &ivp,
            &opts,
        )
        .unwrap();
        dopri = dopri.min(t.elapsed().as_secs_f64());
        assert_eq!(
            d.events.len(),
            events,
            "{N} states: the two runs' events differ"
        );
    }
    (exact, dopri, events, steps)
}

/// The least-squares slope of `ln y` against `ln x`.
fn exponent(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

fn report(name: &str, input: &Input) {
    let rows: Vec<(usize, (f64, f64, usize, usize))> = vec![
        (4, time::<4>(input)),
        (8, time::<8>(input)),
        (12, time::<12>(input)),
        (16, time::<16>(input)),
        (20, time::<20>(input)),
        (24, time::<24>(input)),
        (28, time::<28>(input)),
        (32, time::<32>(input)),
    ];
    println!("\n{name}, {T_END} s simulated, least of {ROUNDS} runs each\n");
    println!(
        "| states | exact per simulated s | Dopri5 1e-10 per simulated s | Dopri5 / exact | events | exact steps |"
    );
    println!("|---|---|---|---|---|---|");
    for (states, (e, d, events, steps)) in &rows {
        println!(
            "| {states} | {:.3} ms | {:.3} ms | {:.1}x | {events} | {steps} |",
            e / T_END * 1e3,
            d / T_END * 1e3,
            d / e
        );
    }
    let fit = |from: usize, pick: fn(&(f64, f64, usize, usize)) -> f64| {
        let pts: Vec<(f64, f64)> = (rows.iter())
            .filter(|(s, _)| *s >= from)
            .map(|(s, r)| (*s as f64, pick(r)))
            .collect();
        exponent(&pts)
    };
    println!(
        "\nfitted exponent p (cost ~ states^p): exact {:.2} (all), {:.2} (8 to 32 states); Dopri5 {:.2} (all), {:.2} (8 to 32)",
        fit(4, |r| r.0),
        fit(8, |r| r.0),
        fit(4, |r| r.1),
        fit(8, |r| r.1)
    );
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported
    report("Harmonic road (1.5 Hz, 0.02 m)", &Input::Harmonic);
    let iso = HarmonicProfile::iso8608(Iso8608Class::C, 0.011, 2.83, 1000, 1).unwrap();
    let profile = iso
        .sampled(200.0, 0.05, false)
        .unwrap()
        .to_time(20.0, 0.0)
        .unwrap();
    report(
        "ISO 8608 class C, 200 m at 20 m/s",
        &Input::Profile(Arc::new(profile)),
    );
}
