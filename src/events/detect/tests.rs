use super::*;
use crate::model::HybridSystem;

/// `x = sin t` as the dense output of a step `[t0, t0 + h]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SinStep {
    pub t0: f64,
    pub h: f64,
}

impl DenseOutput<1> for SinStep {
    fn t_start(&self) -> f64 {
        self.t0
    }
    fn span(&self) -> f64 {
        self.h
    }
    fn eval(&self, s: f64) -> State<1> {
        State::<1>::new((self.t0 + s).sin())
    }
    fn eval_derivative(&self, s: f64) -> State<1> {
        State::<1>::new((self.t0 + s).cos())
    }
    fn clone_box(&self) -> Box<dyn DenseOutput<1>> {
        Box::new(*self)
    }
}

/// Guards `x - level_g`, each with its direction, with or without the analytic rate.
pub(crate) struct Levels {
    pub levels: Vec<(f64, Direction)>,
    pub rate: bool,
}

impl HybridSystem<1> for Levels {
    type Mode = ();
    fn flow(&self, _m: (), t: f64, _x: &State<1>) -> State<1> {
        State::<1>::new(t.cos())
    }
    fn guard_count(&self) -> usize {
        self.levels.len()
    }
    fn guard_direction(&self, _m: (), g: usize) -> Option<Direction> {
        Some(self.levels[g].1)
    }
    fn guard(&self, _m: (), g: usize, _t: f64, x: &State<1>) -> f64 {
        x[0] - self.levels[g].0
    }
    fn guard_rate(&self, _m: (), _g: usize, _t: f64, _x: &State<1>, dx: &State<1>) -> Option<f64> {
        self.rate.then_some(dx[0])
    }
}

fn scan(sys: &Levels, step: SinStep, opts: &EventOptions) -> GuardWatch<1> {
    let mut tr = GuardWatch::<1>::new(sys.guard_count());
    let mut stats = Stats::default();
    let x0 = step.eval(0.0);
    tr.init(sys, (), step.t0, &x0, &[], &mut stats);
    tr.detect(
        sys,
        (),
        &step,
        0.0,
        (step.t0 + step.h, &step.eval(step.h)),
        opts,
        1e-14,
        &mut stats,
    );
    tr
}

#[test]
fn sign_changes_respect_the_direction() {
    // sin t crosses 0.5 upwards at pi/6 inside [0, 1]; a falling guard does not fire.
    let sys = Levels {
        levels: vec![(0.5, Direction::Rising), (0.5, Direction::Falling)],
        rate: true,
    };
    let tr = scan(&sys, SinStep { t0: 0.0, h: 1.0 }, &EventOptions::default());
    assert_eq!(tr.candidates.len(), 1);
    let c = tr.candidates[0];
    assert_eq!((c.guard, c.pre), (0, -1.0));
    assert!(c.lo <= std::f64::consts::FRAC_PI_6 && c.hi >= std::f64::consts::FRAC_PI_6);
}

#[test]
fn a_pair_inside_one_step_is_found_from_the_rate_or_samples() {
    // sin t = 0.99 at 1.429 and 1.713, both inside [1, 2].
    let opts = EventOptions::default();
    for (rate, n_expected) in [(true, 1), (false, 1)] {
        let sys = Levels {
            levels: vec![(0.99, Direction::Rising)],
            rate,
        };
        // Without a rate the default interior samples (8) catch it.
        let tr = scan(&sys, SinStep { t0: 1.0, h: 1.0 }, &opts);
        assert_eq!(tr.candidates.len(), n_expected, "rate {rate}");
        assert!(tr.candidates[0].lo <= 0.429 && tr.candidates[0].hi >= 0.429);
    }
    let none = EventOptions {
        interior_samples: Some(0),
        ..EventOptions::default()
    };
    let sys = Levels {
        levels: vec![(0.99, Direction::Rising)],
        rate: false,
    };
    assert!(
        scan(&sys, SinStep { t0: 1.0, h: 1.0 }, &none)
            .candidates
            .is_empty()
    );
}

#[test]
fn a_touch_is_a_graze_not_a_pair() {
    // sin t touches 1 at pi/2 and turns back.
    let sys = Levels {
        levels: vec![(1.0, Direction::Either)],
        rate: true,
    };
    let tr = scan(&sys, SinStep { t0: 1.0, h: 1.0 }, &EventOptions::default());
    assert!(tr.candidates.is_empty());
    // The memory moved to the step's end.
    assert!((tr.g[0].value - (2.0f64.sin() - 1.0)).abs() < 1e-15);
}

#[test]
fn resuming_inside_a_step_finds_only_later_crossings() {
    let sys = Levels {
        levels: vec![(0.99, Direction::Either)],
        rate: true,
    };
    let step = SinStep { t0: 1.0, h: 1.0 };
    let mut tr = GuardWatch::<1>::new(1);
    let mut stats = Stats::default();
    let opts = EventOptions::default();
    tr.init(&sys, (), 1.0, &step.eval(0.0), &[], &mut stats);
    tr.detect(
        &sys,
        (),
        &step,
        0.0,
        (step.t0 + 1.0, &step.eval(1.0)),
        &opts,
        1e-14,
        &mut stats,
    );
    let first = 0.99f64.asin() - 1.0;
    assert!(tr.candidates[0].hi <= first + 1e-9 || tr.candidates[0].lo <= first);
    // Handled at its root (post sign +): the scan from there finds the way back down.
    tr.resume_at(
        &sys,
        (),
        &step,
        first,
        &step.eval(first),
        &[(0, 1.0)],
        &mut stats,
    );
    tr.detect(
        &sys,
        (),
        &step,
        first,
        (step.t0 + 1.0, &step.eval(1.0)),
        &opts,
        1e-14,
        &mut stats,
    );
    assert_eq!(tr.candidates.len(), 1);
    let second = std::f64::consts::PI - 0.99f64.asin() - 1.0;
    assert!(tr.candidates[0].lo < second && tr.candidates[0].hi >= second);
    assert_eq!(tr.candidates[0].pre, 1.0);
}
