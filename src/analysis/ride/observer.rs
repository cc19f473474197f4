//! What a ride records as it runs: running sums and peaks of every signal on the output
//! grid, the continuous peaks between grid rows, the time in each regime from the events, the
//! spectra and the history rows.

use super::*;

/// Running sums of a signal on a uniform grid (trapezoidal weights).
#[derive(Debug, Clone, Default)]
pub(super) struct Accum {
    sum2: f64,
    sum4: f64,
    /// Largest absolute value on the grid.
    pub(super) peak: f64,
    /// Largest absolute value of the continuous signal (step ends, turning points).
    pub(super) cpeak: f64,
    pub(super) first: Option<f64>,
    pub(super) last: f64,
    pub(super) n: usize,
}

impl Accum {
    pub(super) fn push(&mut self, v: f64) {
        if self.first.is_none() {
            self.first = Some(v);
        }
        self.sum2 += v * v;
        self.sum4 += v.powi(4);
        self.peak = self.peak.max(v.abs());
        self.cpeak = self.cpeak.max(v.abs());
        self.last = v;
        self.n += 1;
    }
    /// Trapezoidal `integral v^2 dt` and `integral v^4 dt`.
    pub(super) fn integrals(&self, dt: f64) -> (f64, f64) {
        let f = self.first.unwrap_or(0.0);
        let l = self.last;
        (
            (self.sum2 - 0.5 * (f * f + l * l)) * dt,
            (self.sum4 - 0.5 * (f.powi(4) + l.powi(4))) * dt,
        )
    }
    /// `sqrt(integral v^2 dt / T)` over the grid's span `T = (n - 1) dt`.
    pub(super) fn rms(&self, dt: f64) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        (self.integrals(dt).0 / ((self.n - 1) as f64 * dt))
            .max(0.0)
            .sqrt()
    }
}

pub(super) struct RideObserver<'a, 'b, 'c, const N: usize, const M: usize> {
    pub(super) w: &'b Weighted<'a, Declared<Vehicle<N>, N>, N, M>,
    pub(super) dt: f64,
    pub(super) next_k: u64,
    pub(super) acc: Accum,
    pub(super) accw: Accum,
    pub(super) travel: Vec<Accum>,
    pub(super) load: Vec<Accum>,
    pub(super) road: Vec<Accum>,
    pub(super) regime_time: Vec<Vec<f64>>,
    pub(super) last_t: f64,
    pub(super) last_mode: Option<VehicleMode>,
    pub(super) static_f: Vec<f64>,
    pub(super) welch: Welch,
    pub(super) planner: FftPlanner<f64>,
    pub(super) history: Option<&'c mut HistorySink<'c>>,
    pub(super) row_buf: Vec<f64>,
    pub(super) events: usize,
    /// Grid rows before this time go to the history only \[s\].
    pub(super) settle: f64,
    /// Scratch of [`Observer::span`], kept between steps.
    pub(super) span_buf: [Vec<f64>; 4],
    /// Where the last piece ended (time, mode, state): its signals there, kept in
    /// `span_buf[1]`, are the next piece's at its start when it starts there.
    pub(super) span_end: Option<(f64, VehicleMode, State<M>)>,
    /// The elements' signals at the point [`Self::peak_signals`] reads (scratch).
    pub(super) signals: std::cell::RefCell<ElementSignals>,
}

impl<'a, 'b, 'c, const N: usize, const M: usize> RideObserver<'a, 'b, 'c, N, M> {
    /// An observer of a ride of `w` (the weighted `v`) sampled as `opts` asks, passing rows to `history`.
    pub(super) fn new(
        w: &'b Weighted<'a, Declared<Vehicle<N>, N>, N, M>,
        v: &Vehicle<N>,
        opts: &RideOptions,
        history: Option<&'c mut HistorySink<'c>>,
    ) -> Result<Self> {
        let kinds: Vec<ElementKind> = (0..v.element_names().len())
            .map(|e| v.element_kind(e))
            .collect();
        let static_f = v.static_forces();
        Ok(RideObserver {
            w,
            dt: opts.dt,
            next_k: 0,
            acc: Accum::default(),
            accw: Accum::default(),
            travel: vec![Accum::default(); kinds.len()],
            load: vec![Accum::default(); kinds.len()],
            road: vec![Accum::default(); v.spec().tracks.len()],
            regime_time: (0..kinds.len())
                .map(|e| vec![0.0; v.regime_names(e).len()])
                .collect(),
            last_t: 0.0,
            last_mode: None,
            static_f: static_f.clone(),
            welch: Welch::new(2, opts.segment, opts.dt)?,
            planner: FftPlanner::new(),
            history,
            row_buf: Vec::new(),
            events: 0,
            settle: opts.settle,
            span_buf: Default::default(),
            span_end: None,
            signals: Default::default(),
        })
    }
}

impl<const N: usize, const M: usize> RideObserver<'_, '_, '_, N, M> {
    pub(super) fn add_regime_time(&mut self, mode: VehicleMode, t: f64) {
        let v = self.w.inner().description();
        let from = self.last_t.max(self.settle);
        if t > from {
            for (e, r) in v.regimes(mode).into_iter().enumerate() {
                self.regime_time[e][r] += t - from;
            }
        }
        self.last_t = t;
    }
}

impl<const N: usize, const M: usize> RideObserver<'_, '_, '_, N, M> {
    /// The signals whose continuous peaks are kept, at `(t, x)` in `mode`: the weighted
    /// acceleration, then each element's travel and dynamic load (see [`Accum::cpeak`]).
    fn peak_signals(&self, mode: VehicleMode, t: f64, x: &State<M>, out: &mut Vec<f64>) {
        let v = self.w.inner().description();
        let xh = head::<N, M>(x);
        out.clear();
        out.push(self.w.weighted(x));
        let mut signals = self.signals.borrow_mut();
        v.element_signals(mode, t, &xh, &mut signals);
        out.extend(signals.deflections.iter().map(|(d, _)| *d));
        out.extend(
            (signals.forces.iter())
                .zip(&self.static_f)
                .map(|(f, s)| f - s),
        );
    }

    /// The time derivatives of [`Self::peak_signals`] at `(t, x)` in `mode`, along the
    /// mode's flow there (exact: see [`Vehicle::element_rates`]). The tracks and the flow are
    /// read at `t`: pass the instant before a knot for the left limit at a piece's end.
    fn peak_rates(&self, mode: VehicleMode, t: f64, x: &State<M>, out: &mut Vec<f64>) {
        let v = self.w.inner().description();
        let dx = crate::model::HybridSystem::flow(self.w, mode, t, x);
        out.clear();
        out.push(self.w.weighted(&dx));
        let mut signals = self.signals.borrow_mut();
        v.element_rates(mode, t, &head::<N, M>(&dx), &mut signals);
        out.extend(signals.deflections.iter().map(|(d, _)| *d));
        out.extend(signals.forces.iter().copied());
    }

    /// The continuous peak of signal `i` so far.
    fn cpeak(&self, i: usize) -> f64 {
        let e = self.travel.len();
        match i {
            0 => self.accw.cpeak,
            i if i <= e => self.travel[i - 1].cpeak,
            i => self.load[i - 1 - e].cpeak,
        }
    }

    /// The accumulator of peak signal `i` (the order of [`Self::peak_signals`]).
    fn peak_accum(&mut self, i: usize) -> &mut Accum {
        let e = self.travel.len();
        match i {
            0 => &mut self.accw,
            i if i <= e => &mut self.travel[i - 1],
            i => &mut self.load[i - 1 - e],
        }
    }
}

/// Iterations of the turning-point search (each halves the bracket or better).
const TURNING_ITERATIONS: usize = 80;

/// The largest `|f|` over `[a, b]` of a signal that is smooth there, given `f` and its slope
/// at the two ends and `probe(t) = (f(t), f'(t))` inside: the ends, and the turning point
/// between them when the slope changes sign, located by the Illinois method on the slope (a
/// root of `f'` on the step's continuous solution: its error in time changes the value only
/// to second order).
fn turning_peak(
    probe: &mut impl FnMut(f64) -> (f64, f64),
    (a, b): (f64, f64),
    (fa, fb): (f64, f64),
    (da, db): (f64, f64),
) -> f64 {
    let ends = fa.abs().max(fb.abs());
    // (NaN slopes or an empty piece: the ends alone)
    let turns = da * db < 0.0 && b > a;
    if !turns {
        return ends;
    }
    let (mut lo, mut hi, mut slo, mut shi) = (a, b, da, db);
    let mut side = 0i8;
    let mut best = ends;
    for _ in 0..TURNING_ITERATIONS {
        let mut t = (lo * shi - hi * slo) / (shi - slo);
        if !(t > lo && t < hi) {
            t = 0.5 * (lo + hi);
            if !(t > lo && t < hi) {
                break;
            }
        }
        let (ft, st) = probe(t);
        best = best.max(ft.abs());
        if st == 0.0 || hi - lo <= 1e-12 * (b - a) {
            break;
        }
        if (st < 0.0) == (slo < 0.0) {
            (lo, slo) = (t, st);
            if side == -1 {
                shi *= 0.5;
            }
            side = -1;
        } else {
            (hi, shi) = (t, st);
            if side == 1 {
                slo *= 0.5;
            }
            side = 1;
        }
    }
    best
}

impl<const N: usize, const M: usize> Observer<VehicleMode, M> for RideObserver<'_, '_, '_, N, M> {
    fn span<D: crate::integrators::DenseOutput<M> + ?Sized>(
        &mut self,
        dense: &D,
        t_a: f64,
        t_b: f64,
        mode: VehicleMode,
    ) -> Result<()> {
        // Continuous peaks: the signals at the piece's ends and, where a signal's slope
        // changes sign inside the piece and the turning point could top the peak so far, at
        // the turning point. The metrics cover the run after the settling time.
        let a = t_a.max(self.settle);
        if t_b < a {
            return Ok(());
        }
        let t0 = dense.t_start();
        // (buffers kept between steps: this runs once per step)
        let [mut fa, mut fb, mut da, mut db] = std::mem::take(&mut self.span_buf);
        let (xa, xb) = (dense.eval(a - t0), dense.eval(t_b - t0));
        let same = |(t, m, x): &(f64, VehicleMode, State<M>)| {
            *t == a && *m == mode && x.iter().zip(&xa).all(|(p, q)| p.to_bits() == q.to_bits())
        };
        if self.span_end.as_ref().is_some_and(same) {
            std::mem::swap(&mut fa, &mut fb);
        } else {
            self.peak_signals(mode, a, &xa, &mut fa);
        }
        self.peak_signals(mode, t_b, &xb, &mut fb);
        self.span_end = Some((t_b, mode, xb));
        let w = t_b - a;
        let mut turning = Vec::new();
        if w > 0.0 {
            // the slopes at the ends: from the right at `a`, from the left at `t_b` (a knot
            // of the road may end the piece)
            self.peak_rates(mode, a, &xa, &mut da);
            self.peak_rates(mode, t_b.next_down().max(a), &xb, &mut db);
            for i in 0..fa.len() {
                // the excursion past the ends of a slope that changes sign once, with a
                // factor 2 of margin
                let bound = fa[i].abs().max(fb[i].abs()) + w * da[i].abs().max(db[i].abs());
                if da[i] * db[i] < 0.0 && bound > self.cpeak(i) {
                    turning.push((i, da[i], db[i]));
                }
            }
        }
        // the ends' peaks, kept in `da` (the slopes are used up)
        da.clear();
        da.extend(fa.iter().zip(&fb).map(|(x, y)| x.abs().max(y.abs())));

        let (mut value, mut rate) = (Vec::new(), Vec::new());
        for (i, sa, sb) in turning {
            let mut probe = |t: f64| {
                let x = dense.eval(t - t0);
                self.peak_signals(mode, t, &x, &mut value);
                self.peak_rates(mode, t, &x, &mut rate);
                (value[i], rate[i])
            };
            let p = turning_peak(&mut probe, (a, t_b), (fa[i], fb[i]), (sa, sb));
            da[i] = da[i].max(p);
        }
        let ga = da;
        for (i, &p) in ga.iter().enumerate() {
            let acc = self.peak_accum(i);
            acc.cpeak = acc.cpeak.max(p);
        }
        self.span_buf = [fa, fb, ga, db];
        Ok(())
    }

    fn sample(&mut self, t: f64, x: &State<M>, mode: VehicleMode) -> Result<()> {
        if self.last_mode.is_none() {
            self.last_mode = Some(mode);
        }
        // Grid rows only (an event instant on the grid comes twice: keep the first).
        // Rows in time order: the grid row k is the first at or after k dt; event rows in
        // between come earlier and are skipped.
        if t < self.next_k as f64 * self.dt - 1e-9 * self.dt {
            return Ok(());
        }
        self.next_k += 1;
        let v = self.w.inner().description();
        let xh = head::<N, M>(x);
        let a = self.w.output(mode, t, x);
        let aw = self.w.weighted(x);
        let mut signals = self.signals.borrow_mut();
        v.element_signals(mode, t, &xh, &mut signals);
        let ElementSignals {
            deflections,
            forces,
            ..
        } = &*signals;
        let heights = |i: usize| v.track(i, t).0;
        if t >= self.settle - 1e-9 * self.dt {
            self.acc.push(a);
            self.accw.push(aw);
            for (e, (d, _)) in deflections.iter().enumerate() {
                self.travel[e].push(*d);
                self.load[e].push(forces[e] - self.static_f[e]);
            }
            for (i, acc) in self.road.iter_mut().enumerate() {
                acc.push(heights(i));
            }
            self.welch.push(&[a, aw], &mut self.planner);
        }
        if let Some(h) = self.history.as_mut() {
            self.row_buf.clear();
            self.row_buf.extend([t, a, aw]);
            self.row_buf.extend(forces);
            self.row_buf.extend((0..self.road.len()).map(heights));
            self.row_buf.extend(deflections.iter().map(|d| d.0));
            self.row_buf.extend(deflections.iter().map(|d| d.1));
            h(&self.row_buf)?;
        }
        Ok(())
    }
    fn event(&mut self, event: &crate::Event<VehicleMode, M>) -> Result<()> {
        self.add_regime_time(event.mode_before, event.t);
        self.last_mode = Some(event.mode_after);
        self.events += 1;
        Ok(())
    }
}
