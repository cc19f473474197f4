//! Growth of the cost with the state size: a chain of `n` masses (2 to 16 of them, 4 to 32
//! states) on a tyre spring over the road, joined by springs and dampers, the top damper
//! two-slope (so the run switches), exact against Dopri5 (rtol 1e-10, atol 1e-12), side by
//! side: 10 s of harmonic road (1.5 Hz, 0.02 m) and 200 m of ISO 8608 class C at 20 m/s (a
//! linear-interpolated profile every 0.05 m: a knot every 2.5 ms). The chain is a mode table
//! written here, the same for every size, so the sizes differ in nothing but the state.
//!
//! Each size is run `ROUNDS` times over 1 s and over 10 s, exact and Dopri5 alternately, and
//! the least wall time of each is kept. The difference of the two lengths gives the marginal
//! cost per simulated second (what a long ride costs), the rest the fixed cost of a run
//! (preparing each mode's closed form). The report gives both, the ratio, and the exponent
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

/// Simulated seconds of the long run.
const T_END: f64 = 10.0;

/// Simulated seconds of the short run (the fixed cost's).
const T_SHORT: f64 = 1.0;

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

/// One size's costs: for the exact integrator and Dopri5, the marginal cost per simulated
/// second \[s/s\] (the least wall time of a run of `T_END` less that of a run of `T_SHORT`,
/// over the difference) and the fixed cost of a run \[s\] (preparing the modes: the short
/// run less its simulated time at the marginal cost); and the long exact run's events and
/// steps.
#[derive(Clone, Copy)]
struct Costs {
    exact: (f64, f64),
    dopri: (f64, f64),
    events: usize,
    steps: usize,
}

fn time<const N: usize>(input: &Input) -> Costs {
    let sys = chain::<N>(input);
    // the top mass moving up at 0.05 m/s (in rebound): from rest, the top damper's rate
    // would leave zero at an order beyond the start rule's 12 in the longer chains
    let mut x0 = State::<N>::zeros();
    x0[N - 1] = 0.05;
    let ivp = |t_end| Ivp {
        t0: 0.0,
        t_end,
        x0,
        mode: 1,
    };
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let mut least = [f64::INFINITY; 4];
    let (mut events, mut steps) = (0, 0);
    for _ in 0..ROUNDS {
        for (i, t_end) in [T_SHORT, T_END].into_iter().enumerate() {
            let t = Instant::now();
            let sol = solve(&sys, &mut Exact::new(), &ivp(t_end), &opts).unwrap();
            least[2 * i] = least[2 * i].min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            let d = solve(
                &sys,
                &mut Dopri5::new().tolerances(1e-10, 1e-12),
                &ivp(t_end),
                &opts,
            )
            .unwrap();
            least[2 * i + 1] = least[2 * i + 1].min(t.elapsed().as_secs_f64());
            assert_eq!(
                d.events.len(),
                sol.events.len(),
                "{N} states: the two runs' events differ"
            );
            (events, steps) = (sol.events.len(), sol.stats.accepted_steps);
        }
    }
    let split = |short: f64, long: f64| {
        let marginal = (long - short) / (T_END - T_SHORT);
        (marginal, (short - marginal * T_SHORT).max(0.0))
    };
    Costs {
        exact: split(least[0], least[2]),
        dopri: split(least[1], least[3]),
        events,
        steps,
    }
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
    let rows: Vec<(usize, Costs)> = vec![
        (4, time::<4>(input)),
        (8, time::<8>(input)),
        (12, time::<12>(input)),
        (16, time::<16>(input)),
        (20, time::<20>(input)),
        (24, time::<24>(input)),
        (28, time::<28>(input)),
        (32, time::<32>(input)),
    ];
    println!(
        "\n{name}: runs of {T_SHORT} s and {T_END} s, least of {ROUNDS} each; marginal cost per simulated second, fixed cost per run\n"
    );
    println!(
        "| states | exact per simulated s | Dopri5 1e-10 per simulated s | Dopri5 / exact | exact fixed | Dopri5 fixed | events | exact steps |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (states, c) in &rows {
        println!(
            "| {states} | {:.3} ms | {:.3} ms | {:.1}x | {:.3} ms | {:.3} ms | {} | {} |",
            c.exact.0 * 1e3,
            c.dopri.0 * 1e3,
            c.dopri.0 / c.exact.0,
            c.exact.1 * 1e3,
            c.dopri.1 * 1e3,
            c.events,
            c.steps
        );
    }
    let fit = |from: usize, pick: fn(&Costs) -> f64| {
        let pts: Vec<(f64, f64)> = (rows.iter())
            .filter(|(s, _)| *s >= from)
            .map(|(s, c)| (*s as f64, pick(c)))
            .collect();
        exponent(&pts)
    };
    println!(
        "\nfitted exponent p (marginal cost ~ states^p): exact {:.2} (all), {:.2} (8 to 32 states); Dopri5 {:.2} (all), {:.2} (8 to 32); exact fixed cost {:.2} (8 to 32)",
        fit(4, |c| c.exact.0),
        fit(8, |c| c.exact.0),
        fit(4, |c| c.dopri.0),
        fit(8, |c| c.dopri.0),
        fit(8, |c| c.exact.1.max(1e-9)),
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
