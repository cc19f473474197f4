//! A user-defined piecewise-linear model: the quarter car driving over one half-sine bump.
//!
//! Ground input `x0(t) = H sin(W (t - t_on))` for `t_on <= t <= t_on + d` (`W = pi / d`), zero
//! otherwise. In the paper's coordinates (`y1 = x1 - x0`, `y2 = x2 - x1`) the input enters as the
//! forcing `-x0'' = H W^2 sin(W (t - t_on))` on `dy3/dt` while on the bump, and as a *reset* at
//! both ends of the bump, where `dx0/dt` jumps: `y3 -> y3 - H W` at `t_on` and again at
//! `t_on + d`. The mode is (phase of the input, damper mode); guards: `dy2/dt = 0` (damper
//! switch) and the two time events `t = t_on`, `t = t_on + d`.
//!
//! Parameters: the `paper` car, `H = 0.05 m`, `d = 0.1 s`, `t_on = 0.2 s`, 3 s simulated.
//!
//! Demonstrates: implementing `HybridSystem` and `PiecewiseLinear` for one's own model, time
//! events, state resets, and the same model under the exact integrator and Dopri5.
//!
//! ```sh
//! cargo run --release --example two_mass_bump
//! ```

use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::{
    Direction, EventAction, ExpPolyTerm, Forcing, HybridSystem, LinearGuard, PiecewiseLinear,
    QuarterCarParams, State,
};
use jounce::paper::DamperMode;
use jounce::{Ivp, SolveOptions, solve};
use nalgebra::SMatrix;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Before,
    OnBump,
    After,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Mode {
    phase: Phase,
    damper: DamperMode,
}

struct BumpCar {
    p: QuarterCarParams,
    height: f64,
    t_on: f64,
    duration: f64,
}

impl BumpCar {
    fn w(&self) -> f64 {
        std::f64::consts::PI / self.duration
    }
    fn ground_accel(&self, mode: Mode, t: f64) -> f64 {
        match mode.phase {
            Phase::OnBump => {
                -self.height * self.w() * self.w() * (self.w() * (t - self.t_on)).sin()
            }
            _ => 0.0,
        }
    }
}

const DAMPER: usize = 0;
const BUMP_START: usize = 1;
const BUMP_END: usize = 2;

impl HybridSystem<4> for BumpCar {
    type Mode = Mode;
    fn flow(&self, mode: Mode, t: f64, x: &State<4>) -> State<4> {
        let mut dx = self.p.matrix(mode.damper) * x;
        dx[2] -= self.ground_accel(mode, t);
        dx
    }
    fn guard_count(&self) -> usize {
        3
    }
    fn guard_direction(&self, mode: Mode, g: usize) -> Option<Direction> {
        match (g, mode.phase) {
            (DAMPER, _) => Some(match mode.damper {
                DamperMode::Compression => Direction::Rising,
                DamperMode::Rebound => Direction::Falling,
            }),
            (BUMP_START, Phase::Before) | (BUMP_END, Phase::OnBump) => Some(Direction::Rising),
            _ => None,
        }
    }
    fn guard(&self, mode: Mode, g: usize, t: f64, x: &State<4>) -> f64 {
        self.linear_guard(mode, g).eval(t, x)
    }
    fn guard_rate(
        &self,
        mode: Mode,
        g: usize,
        _t: f64,
        _x: &State<4>,
        dx: &State<4>,
    ) -> Option<f64> {
        Some(self.linear_guard(mode, g).rate(dx))
    }
    fn on_event(&self, mode: Mode, g: usize, _t: f64, x: &State<4>) -> EventAction<Mode, 4> {
        let mut y = *x;
        let next = match g {
            DAMPER => Mode {
                damper: mode.damper.other(),
                ..mode
            },
            BUMP_START | BUMP_END => {
                // dx0/dt jumps by +H W at the start and by +H W (from -H W to 0) at the end.
                y[2] -= self.height * self.w();
                Mode {
                    phase: if g == BUMP_START {
                        Phase::OnBump
                    } else {
                        Phase::After
                    },
                    ..mode
                }
            }
            _ => mode,
        };
        EventAction::Switch {
            mode: next,
            state: y,
        }
    }
    fn guard_name(&self, g: usize) -> String {
        ["dy2/dt", "bump start", "bump end"][g.min(2)].into()
    }
}

impl PiecewiseLinear<4> for BumpCar {
    fn matrix(&self, mode: Mode) -> SMatrix<f64, 4, 4> {
        self.p.matrix(mode.damper)
    }
    fn forcing(&self, mode: Mode) -> Forcing<4> {
        match mode.phase {
            Phase::OnBump => {
                let w = self.w();
                // H W^2 sin(W (t - t_on)) = H W^2 cos(W t - W t_on - pi/2)
                let v = State::<4>::new(0.0, 0.0, self.height * w * w, 0.0);
                Forcing::none().with(ExpPolyTerm::cos_phase(
                    w,
                    -w * self.t_on - std::f64::consts::FRAC_PI_2,
                    v,
                ))
            }
            _ => Forcing::none(),
        }
    }
    fn linear_guard(&self, _mode: Mode, g: usize) -> LinearGuard<4> {
        match g {
            BUMP_START => LinearGuard::at_time(self.t_on),
            BUMP_END => LinearGuard::at_time(self.t_on + self.duration),
            _ => LinearGuard::component(3),
        }
    }
}

fn main() -> Result<(), jounce::Error> {
    let car = BumpCar {
        p: QuarterCarParams::paper(),
        height: 0.05,
        t_on: 0.2,
        duration: 0.1,
    };
    // At rest on flat ground the damper mode is resolved from Eq. (12)-like reasoning by the
    // default rule; we start in compression with everything at zero.
    let ivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<4>::zeros(),
        mode: Mode {
            phase: Phase::Before,
            damper: DamperMode::Compression,
        },
    };
    let exact = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default())?;
    let rk = solve(
        &car,
        &mut Dopri5::new().tolerances(1e-11, 1e-13),
        &ivp,
        &SolveOptions::default(),
    )?;
    println!(
        "{} events (exact), {} (dopri5)",
        exact.events.len(),
        rk.events.len()
    );
    let mut worst: f64 = 0.0;
    for (a, b) in exact.events.iter().zip(&rk.events) {
        worst = worst.max((a.t - b.t).abs());
    }
    for e in exact.events.iter().take(6) {
        println!(
            "  t = {:.9} s  {:<10}  {:?} -> {:?}",
            e.t,
            car.guard_name(e.guards[0]),
            e.mode_before,
            e.mode_after
        );
    }
    let peak = exact
        .segments()
        .iter()
        .flat_map(|s| {
            (0..=8).map(move |k| s.eval(s.t_start + (s.t_end - s.t_start) * k as f64 / 8.0)[1])
        })
        .fold(f64::INFINITY, f64::min);
    println!("largest suspension compression: {:.4} m", -peak);
    println!("largest event-time difference exact vs dopri5 (rtol 1e-11): {worst:.2e} s");
    println!(
        "final state difference: {:.2e}",
        (exact.x_final - rk.x_final).amax()
    );
    assert_eq!(exact.events.len(), rk.events.len());
    assert!(worst < 1e-8);
    Ok(())
}
