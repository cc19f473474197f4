//! The vehicle as a piecewise-linear description: each mode's matrix, forcing and guards
//! ([`Declare`]), and its named states and outputs (element forces, travels, body points;
//! [`Labelled`](crate::model::Labelled)).

use std::sync::Arc;

use super::elements::SLIP_UP;
use super::*;
use crate::model::profile::Profile;

impl<const N: usize> Declare<N> for Vehicle<N> {
    type Mode = VehicleMode;

    fn mode_count(&self) -> usize {
        self.modes
    }

    fn mode_index(&self, mode: VehicleMode) -> usize {
        mode.0 as usize
    }

    fn guard_count(&self) -> usize {
        self.guards.len()
    }

    fn guard_name(&self, guard: usize) -> String {
        let (e, l) = self.guards[guard];
        self.elements[e].guards[l].name.clone()
    }

    fn declare(&self, mode: VehicleMode) -> ModeSpec<VehicleMode, N> {
        let stuck = self.stuck(mode);
        let mut sum = SecondOrder::new(N / 2);
        let mut guards = Vec::new();
        for e in &self.elements {
            let r = regime_of(e, mode);
            sum.add(e, e.laws[r], &self.tracks);
            // (a holding element's guards on its force are formed below, from the flow)
            let tied = |id: usize| {
                stuck.iter().any(|&f| {
                    let l = id - e.first_guard;
                    friction::tied(e, l, &self.elements[f])
                })
            };
            guards.extend(
                self.element_guards(e, r, mode)
                    .into_iter()
                    .filter(|(id, _)| !tied(*id)),
            );
        }
        let n = N / 2;
        let mut a = SMatrix::<f64, N, N>::zeros();
        let mut fconst = State::<N>::zeros();
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            let m = self.mass[i];
            for j in 0..n {
                a[(n + i, j)] = -sum.k[(i, j)] / m;
                a[(n + i, n + j)] = -sum.c[(i, j)] / m;
            }
            fconst[n + i] = sum.b[i] / m;
        }
        let forcing = sum.forcing(fconst, &self.mass);
        if stuck.is_empty() {
            return ModeSpec {
                matrix: a,
                forcing,
                guards,
            };
        }
        let holding = friction::Holding::<N>::new(&self.elements, &stuck, &self.mass);
        for (k, &i) in stuck.iter().enumerate() {
            let e = &self.elements[i];
            for &(l, dir, next) in &e.watch[regime_of(e, mode)] {
                if e.guards[l].on != GuardOn::Holding {
                    continue;
                }
                let next_mode = self.breakaway(mode, i, next);
                let edge = (e.laws[next].c, &e.j);
                guards.push((
                    e.first_guard + l,
                    GuardSpec {
                        guard: holding.guard(k, &a, &forcing, edge, e.guards[l].offset),
                        direction: dir,
                        action: Transition::Exit { mode: next_mode },
                    },
                ));
            }
        }
        let (matrix, forcing) = holding.project(&a, &forcing);
        ModeSpec {
            matrix,
            forcing,
            guards,
        }
    }

    /// The next sample instant `k / hz` after `t` of any sampled controller.
    fn next_time_event(&self, _mode: VehicleMode, t: f64) -> Option<f64> {
        self.clocks
            .iter()
            .map(|&hz| next_sample(hz, t))
            .reduce(f64::min)
    }

    /// A sampled controller's clock guard (`<name>#sample`) is a clock: its next sample
    /// instant `k / hz` after `t`, the time event that ends a step there.
    fn clock_instant(&self, _mode: VehicleMode, guard: usize, t: f64) -> Option<f64> {
        let e = (self.elements.iter())
            .find(|e| (e.first_guard..e.first_guard + e.guards.len()).contains(&guard))?;
        let hz = e.clock?;
        matches!(e.guards[guard - e.first_guard].on, GuardOn::Clock { .. })
            .then(|| next_sample(hz, t))
    }

    /// The stiff elements' relative coordinates; none in a mode where friction sticks (its
    /// projected matrix is formed in the state's own).
    fn coordinates(&self, mode: VehicleMode) -> Option<Coordinates<N>> {
        if !self.stuck(mode).is_empty() {
            return None;
        }
        let rel = self.relative.as_ref()?;
        Some(rel.coordinates(&self.elements, &self.mass, mode))
    }
}

impl<const N: usize> Vehicle<N> {
    /// The mode after element `f` lets go of the motion it holds in `mode` into its regime
    /// `next`. For friction breaking away, the elements beside it (a damper between the same
    /// points) take the regime of the motion's new sign, their rate's zero having been held,
    /// not crossed.
    fn breakaway(&self, mode: VehicleMode, f: usize, next: usize) -> VehicleMode {
        let fe = &self.elements[f];
        let r = regime_of(fe, mode) as u32;
        let mut id = mode.0 - r * fe.stride + next as u32 * fe.stride;
        if fe.kind != ElementKind::Friction {
            return VehicleMode(id);
        }
        let dir = if next == SLIP_UP { 1.0 } else { -1.0 };
        for e in &self.elements {
            if e.laws.len() < 2 || e.kind != ElementKind::Damper {
                continue;
            }
            if let Some(s) = friction::beside(e, fe) {
                let r = regime_of(e, VehicleMode(id));
                let r2 = regime_at(e, 0.0, s * dir * f64::MIN_POSITIVE, 0.0);
                id = id - r as u32 * e.stride + r2 as u32 * e.stride;
            }
        }
        VehicleMode(id)
    }

    /// The clock guard `l` of sampled element `e` (at `hz` samples a second) in `mode`, and
    /// what a sample does: every sampled element of that rate takes the setting its
    /// controller's rule gives for the signs it is at (a record only, when none changes). One
    /// clock per rate: `None` for an element whose rate an element before it has (that one's
    /// clock samples both).
    fn sample(
        &self,
        e: &Element,
        l: usize,
        hz: f64,
        mode: VehicleMode,
    ) -> Option<(LinearGuard<N>, Transition<VehicleMode, N>)> {
        let first = self.elements.iter().find(|o| o.clock == Some(hz))?;
        if !std::ptr::eq(first, e) {
            return None;
        }
        let mut id = mode.0;
        for o in self.elements.iter().filter(|o| o.clock == Some(hz)) {
            let r = regime_of(o, mode);
            let next = super::elements::sampled(o, r);
            id = id - r as u32 * o.stride + next as u32 * o.stride;
        }
        let lg = &e.guards[l];
        // sin(pi hz t) = Re(-i e^{i pi hz t}): zero at every k / hz
        let w = std::f64::consts::PI * hz;
        let mut time = Forcing::none();
        time.terms.push(ExpPolyTerm {
            coeff: CVector::<1>::new(Complex::new(0.0, -lg.sign)),
            rate: Complex::new(0.0, w),
            power: 0,
        });
        let guard = LinearGuard::affine(State::<N>::zeros(), 0.0).plus_time(time);
        let action = if id == mode.0 {
            Transition::Record
        } else {
            Transition::to(VehicleMode(id))
        };
        Some((guard, action))
    }

    /// The guards element `e` watches in its regime `r` of `mode`, each with the mode its
    /// crossing leads to.
    fn element_guards(
        &self,
        e: &Element,
        r: usize,
        mode: VehicleMode,
    ) -> Vec<(usize, GuardSpec<VehicleMode, N>)> {
        let n = N / 2;
        let mut guards = Vec::with_capacity(e.watch[r].len());
        for &(l, dir, next) in &e.watch[r] {
            let lg = &e.guards[l];
            let mut cv = State::<N>::zeros();
            let guard = match (lg.on, &e.hook) {
                (GuardOn::Holding, _) => continue,
                (GuardOn::Clock { hz }, _) => {
                    if let Some((g, action)) = self.sample(e, l, hz, mode) {
                        guards.push((
                            e.first_guard + l,
                            GuardSpec {
                                guard: g,
                                direction: dir,
                                action,
                            },
                        ));
                    }
                    continue;
                }
                // a hook point's velocity: a body point's, no road in it
                (GuardOn::Hook, Some(h)) => {
                    for i in 0..n {
                        cv[n + i] = lg.sign * h[i];
                    }
                    LinearGuard::affine(cv, lg.offset)
                }
                (on, _) => {
                    let rate = on != GuardOn::Deflection;
                    for i in 0..n {
                        cv[if rate { n + i } else { i }] = lg.sign * e.j[i];
                    }
                    LinearGuard::affine(cv, lg.offset).plus_time(self.time_terms(e, rate, lg.sign))
                }
            };
            let next_mode = VehicleMode(mode.0 - r as u32 * e.stride + next as u32 * e.stride);
            guards.push((
                e.first_guard + l,
                GuardSpec {
                    guard,
                    direction: dir,
                    action: Transition::to(next_mode),
                },
            ));
        }
        guards
    }
}

/// A road profile's term of the generalised force: the profile, the order of its derivative
/// and the coefficient vector.
type ProfileTerm = (Arc<Profile>, u32, DVector<f64>);

/// A mode's second-order system M q'' + C q' + K q = b + road, summed element by element.
struct SecondOrder {
    k: DMatrix<f64>,
    c: DMatrix<f64>,
    b: DVector<f64>,
    /// Per angular frequency, the generalised force's complex amplitude.
    road: Vec<(f64, DVector<Complex<f64>>)>,
    /// Per profile and derivative order, its coefficient vector.
    profile: Vec<ProfileTerm>,
}

impl SecondOrder {
    fn new(n: usize) -> Self {
        SecondOrder {
            k: DMatrix::zeros(n, n),
            c: DMatrix::zeros(n, n),
            b: DVector::zeros(n),
            road: Vec::new(),
            profile: Vec::new(),
        }
    }

    /// Adds element `e` under its regime's `law`, with its road terms under `tracks`.
    fn add(&mut self, e: &Element, law: Law, tracks: &[TrackInput]) {
        let n = self.b.len();
        let jj = &e.j * e.j.transpose();
        self.k += law.k * &jj;
        self.c += law.c * &jj;
        // Generalised force -j F; the static loads cancel gravity, so only the
        // difference from the element's static force remains.
        self.b -= (law.f - e.f0) * &e.j;
        for &(tr, s) in &e.road {
            let ti = &tracks[tr];
            for &(p, w) in &ti.harmonics {
                let amp = Complex::new(0.0, -1.0) * p * law.k + p * (w * law.c);
                let slot = match self.road.iter().position(|(rw, _)| *rw == w) {
                    Some(i) => i,
                    None => {
                        self.road.push((w, DVector::zeros(n)));
                        self.road.len() - 1
                    }
                };
                for i in 0..n {
                    self.road[slot].1[i] -= amp * (s * e.j[i]);
                }
            }
            if let Some(pr) = &ti.profile {
                self.add_profile(e, law, s, pr);
            }
        }
    }

    /// Adds the terms of the road profile `pr` under element `e` (`s` times its height).
    fn add_profile(&mut self, e: &Element, law: Law, s: f64, pr: &Arc<Profile>) {
        let n = self.b.len();
        for (order, coef) in [(0u32, law.k), (1, law.c)] {
            if coef == 0.0 {
                continue;
            }
            let slot = match self
                .profile
                .iter()
                .position(|(q, o, _)| Arc::ptr_eq(q, pr) && *o == order)
            {
                Some(i) => i,
                None => {
                    self.profile.push((pr.clone(), order, DVector::zeros(n)));
                    self.profile.len() - 1
                }
            };
            for i in 0..n {
                self.profile[slot].2[i] -= coef * s * e.j[i];
            }
        }
    }

    /// The first-order forcing: the constant `fconst`, then the road's harmonic and profile
    /// terms divided by the `mass` of each degree of freedom.
    fn forcing<const N: usize>(self, fconst: State<N>, mass: &[f64]) -> Forcing<N> {
        let n = N / 2;
        let mut forcing = Forcing::none();
        if fconst.iter().any(|&v| v != 0.0) {
            forcing = forcing.with(ExpPolyTerm::constant(fconst));
        }
        for (w, amp) in &self.road {
            let mut froad = CVector::<N>::zeros();
            for i in 0..n {
                froad[n + i] = amp[i] / mass[i];
            }
            if froad.iter().any(|v| v.re != 0.0 || v.im != 0.0) {
                forcing = forcing.with(ExpPolyTerm {
                    coeff: froad,
                    rate: Complex::new(0.0, *w),
                    power: 0,
                });
            }
        }
        for (pr, order, coef) in self.profile {
            let mut v = State::<N>::zeros();
            for i in 0..n {
                v[n + i] = coef[i] / mass[i];
            }
            if v.iter().any(|&c| c != 0.0) {
                forcing = forcing.with_input(pr, order, v);
            }
        }
        forcing
    }
}

impl<const N: usize> crate::model::Labelled<N> for Declared<Vehicle<N>, N> {
    fn state_names(&self) -> Vec<String> {
        self.description().state_names.clone()
    }
    fn state_units(&self) -> Vec<String> {
        self.description()
            .state_units
            .iter()
            .map(|u| u.to_string())
            .collect()
    }
    fn output_names(&self) -> Vec<String> {
        let v = self.description();
        let mut names: Vec<String> = v
            .elements
            .iter()
            .map(|e| format!("{}.force", e.name))
            .collect();
        names.extend(v.spec.tracks.iter().map(|t| format!("road.{}", t.name)));
        names.extend(v.dof_names.iter().map(|d| format!("{d}.acc")));
        names
    }
    fn output_docs(&self) -> Vec<(String, String)> {
        let v = self.description();
        let mut docs: Vec<(String, String)> = v
            .elements
            .iter()
            .map(|e| {
                ("N".to_string(), format!("force of {} `{}`; positive in tension (a damper's in extension; a loaded tyre's is negative); static load included", e.kind.name(), e.name))
            })
            .collect();
        docs.extend(v.spec.tracks.iter().map(|t| {
            (
                "m".to_string(),
                format!("road height under track `{}`", t.name),
            )
        }));
        docs.extend(v.dof_names.iter().map(|d| {
            let unit = if d.ends_with(".z") {
                "m/s^2"
            } else {
                "rad/s^2"
            };
            (unit.to_string(), format!("acceleration of `{d}`"))
        }));
        docs
    }
    fn outputs(&self, mode: VehicleMode, t: f64, x: &State<N>, out: &mut Vec<f64>) {
        let v = self.description();
        // Each track's road once per sample (the forces of the tyres on it and its column).
        let roads: smallvec::SmallVec<[(f64, f64); 4]> =
            (0..v.tracks.len()).map(|i| v.track(i, t)).collect();
        let first = out.len();
        out.extend(
            v.elements
                .iter()
                .map(|e| Vehicle::<N>::force(e, mode, v.deflection_on(e, x, |tr| roads[tr]))),
        );
        v.hold(mode, &mut out[first..]);
        out.extend(roads.iter().map(|r| r.0));
        let dx = crate::model::HybridSystem::flow(self, mode, t, x);
        out.extend(dx.iter().skip(N / 2).copied());
    }
    fn mode_name(&self, mode: VehicleMode) -> String {
        self.description().mode_label(mode)
    }
    fn event_names(
        &self,
        guards: &[usize],
        before: VehicleMode,
        after: VehicleMode,
    ) -> (String, String, String) {
        let v = self.description();
        // the guards' elements, and any other whose regime the transition set (a damper
        // beside a friction element that breaks away)
        let mut els: smallvec::SmallVec<[usize; 8]> =
            guards.iter().filter_map(|&g| v.guard_element(g)).collect();
        for (i, e) in v.elements.iter().enumerate() {
            if e.laws.len() > 1 && regime_of(e, before) != regime_of(e, after) && !els.contains(&i)
            {
                els.push(i);
            }
        }
        els.sort_unstable();
        els.dedup();
        let join =
            |f: &dyn Fn(usize) -> String| els.iter().map(|&i| f(i)).collect::<Vec<_>>().join("+");
        (
            join(&|i| v.elements[i].name.clone()),
            join(&|i| v.regime_name(i, before).to_string()),
            join(&|i| v.regime_name(i, after).to_string()),
        )
    }
}

/// The first sample instant `k / hz` after `t` (as the float `k / hz` rounds: the instant a
/// step ends on and a sample fires at). Past `2^53` samples, where consecutive `k` no longer
/// differ, the next float after `t`, so that a run still moves on.
fn next_sample(hz: f64, t: f64) -> f64 {
    let mut k = (t * hz).floor() + 1.0;
    for _ in 0..4 {
        if k / hz > t {
            return k / hz;
        }
        k += 1.0;
    }
    t.next_up()
}
