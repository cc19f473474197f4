//! Held motions: Coulomb friction's sticking phase, and a skyhook or groundhook holding its
//! hook point still. While elements hold, the motion each one holds stays at zero: a sticking
//! friction element's extension rate, a held hook's absolute velocity (its constraint row
//! `c`, `c . dq/dt = 0`). The forces that hold them are those that keep those rates at zero,
//! `F = W (A x + f)` with `W = G^-1 C^T`, `G = C M^-1 J^T` (`J` the holding elements'
//! deflection rows, along which their forces act; `C` their constraint rows, `J` itself for
//! friction), linear in the state and the input. The flow of such a mode is the free flow
//! with those forces added, `dx/dt = P (A x + f)`, `P = I + B W` (`B` the columns the forces
//! enter by): linear again, so every integrator, the exact one included, runs it like any
//! other mode. Each holding element's force, against the band it may hold within, is a guard
//! of the mode: friction's static force (its breakaway), a hook's forces on either side of
//! its surface (its release). The derivation: `docs/vehicle-model.md`, *Friction* and
//! *Skyhook and groundhook*.

use nalgebra::{Complex, DMatrix, DVector, SMatrix};

use super::elements::{HELD, STICK};
use super::{Element, ElementKind, VehicleMode, regime_of};
use crate::error::{Error, Result};
use crate::model::State;
use crate::model::pwl::{Forcing, InputTerm, LinearGuard};

impl super::Assembly {
    /// The elements holding a motion in `mode` (sticking friction, held hooks), by index.
    pub(super) fn stuck(&self, mode: VehicleMode) -> smallvec::SmallVec<[usize; 4]> {
        (self.holders.iter().copied())
            .filter(|&i| holds(&self.elements[i], regime_of(&self.elements[i], mode)))
            .collect()
    }

    /// The holding forces of the elements holding in `mode` from the forces of all the
    /// others (`forces`, every element's, the holding ones' entries overwritten): each
    /// holding element's force is the one that keeps its held rate at zero against the
    /// others' generalised forces, `G F = C M^-1 Q`. Nothing to do (and no work) without an
    /// element that can hold.
    pub(super) fn hold(&self, mode: VehicleMode, forces: &mut [f64]) {
        if self.holders.is_empty() {
            return;
        }
        hold(&self.elements, &self.mass, &self.stuck(mode), forces);
    }
}

/// Whether element `e` holds a motion in its regime `r`.
fn holds(e: &Element, r: usize) -> bool {
    match e.kind {
        ElementKind::Friction => r == STICK,
        _ => e.hook.is_some() && e.clock.is_none() && r >= HELD,
    }
}

/// The row of the rate element `e` holds at zero while it holds: a hook's point velocity,
/// friction's own extension rate.
fn constraint(e: &Element) -> &DVector<f64> {
    e.hook.as_ref().unwrap_or(&e.j)
}

/// `G = C M^-1 J^T` of the elements `which` (row: a held rate; column: a holding force).
fn gram(elements: &[Element], which: &[usize], mass: &[f64]) -> DMatrix<f64> {
    let k = which.len();
    DMatrix::<f64>::from_fn(k, k, |a, b| {
        let (ca, jb) = (constraint(&elements[which[a]]), &elements[which[b]].j);
        (0..mass.len()).map(|i| ca[i] * jb[i] / mass[i]).sum()
    })
}

/// The inverse of [`gram`] (`None` when singular to rounding).
fn gram_inverse(elements: &[Element], which: &[usize], mass: &[f64]) -> Option<DMatrix<f64>> {
    gram(elements, which, mass).try_inverse()
}

/// The holding forces of the holding elements of one mode as linear forms of the free flow.
pub(super) struct Holding<const N: usize> {
    /// Per holding element, `W_a`: its holding force is `W_a . (A x + f)`.
    rows: Vec<State<N>>,
    /// Per holding element, the sign of `(G^-1)_aa`: how its held rate's acceleration
    /// follows its force once it lets go (`+1` for friction, `G` being positive definite).
    signs: Vec<f64>,
    /// The projection `P = I + B W` of the free flow onto the sticking constraint.
    p: SMatrix<f64, N, N>,
}

impl<const N: usize> Holding<N> {
    /// The holding forces of the elements `stuck` (a set [`check`] found independent).
    pub(super) fn new(elements: &[Element], stuck: &[usize], mass: &[f64]) -> Self {
        let n = N / 2;
        let k = stuck.len();
        // `check` refused dependent elements at assembly, so the inverse exists; should it
        // not, no force holds them (the free flow), which the event log would show.
        let s = gram_inverse(elements, stuck, mass).unwrap_or_else(|| DMatrix::zeros(k, k));
        let rows: Vec<State<N>> = (0..k)
            .map(|a| {
                let mut w = State::<N>::zeros();
                for b in 0..k {
                    let cb = constraint(&elements[stuck[b]]);
                    for i in 0..n {
                        w[n + i] += s[(a, b)] * cb[i];
                    }
                }
                w
            })
            .collect();
        let signs = (0..k)
            .map(|a| if s[(a, a)] < 0.0 { -1.0 } else { 1.0 })
            .collect();
        let mut p = SMatrix::<f64, N, N>::identity();
        for (a, w) in rows.iter().enumerate() {
            let ja = &elements[stuck[a]].j;
            // the element's force F enters the rates as -j F / m
            for i in 0..n {
                let bi = -ja[i] / mass[i];
                if bi != 0.0 {
                    for c in 0..N {
                        p[(n + i, c)] += bi * w[c];
                    }
                }
            }
        }
        Holding { rows, signs, p }
    }

    /// The sticking mode's matrix and forcing from the free ones: `P A`, `P f`.
    pub(super) fn project(
        &self,
        a: &SMatrix<f64, N, N>,
        f: &Forcing<N>,
    ) -> (SMatrix<f64, N, N>, Forcing<N>) {
        let pc = self.p.map(|v| Complex::new(v, 0.0));
        let mut out = f.clone();
        for term in &mut out.terms {
            term.coeff = pc * term.coeff;
        }
        for input in &mut out.input {
            input.coeff = self.p * input.coeff;
        }
        (self.p * a, out)
    }

    /// The holding force of holding element `a` (its place in the list) against the force
    /// of the regime it would let go into, as a guard `s (F_a(t, x) - c v_a) + offset`, from
    /// the free matrix and forcing: `s` the element's sign (`+1` for friction, whose regimes
    /// have `c = 0`, so `F_a + offset`), `c` the damping of that regime and `v_a = j_a .
    /// dq/dt` its extension rate (`rate` the row `j_a`).
    pub(super) fn guard(
        &self,
        a: usize,
        m: &SMatrix<f64, N, N>,
        f: &Forcing<N>,
        (c, rate): (f64, &DVector<f64>),
        offset: f64,
    ) -> LinearGuard<N> {
        let w = &self.rows[a];
        let flip = self.signs[a] < 0.0;
        // (a positive element's offset is summed first, as friction's always was)
        let mut g = LinearGuard::affine(m.transpose() * w, if flip { 0.0 } else { offset });
        for term in &f.terms {
            let c: Complex<f64> = (0..N).map(|i| term.coeff[i] * w[i]).sum();
            if term.rate == Complex::new(0.0, 0.0) && term.power == 0 {
                g.d += c.re;
            } else if c != Complex::new(0.0, 0.0) {
                g.time.terms.push(crate::model::ExpPolyTerm {
                    coeff: nalgebra::SVector::<Complex<f64>, 1>::new(c),
                    rate: term.rate,
                    power: term.power,
                });
            }
        }
        for input in &f.input {
            let c = input.coeff.dot(w);
            if c != 0.0 {
                g.time.input.push(InputTerm {
                    signal: input.signal.clone(),
                    order: input.order,
                    coeff: State::<1>::new(c),
                });
            }
        }
        if c != 0.0 {
            let n = N / 2;
            for i in 0..n {
                g.c[n + i] -= c * rate[i];
            }
        }
        if flip {
            g.c = -g.c;
            g.d = -g.d + offset;
            for t in &mut g.time.terms {
                t.coeff = -t.coeff;
            }
            for t in &mut g.time.input {
                t.coeff = -t.coeff;
            }
        }
        g
    }

    /// The rates' columns of the road under a track (`b_z`, `b_zd` of the free flow), as the
    /// sticking mode takes them.
    pub(super) fn project_columns(&self, b: (State<N>, State<N>)) -> (State<N>, State<N>) {
        (self.p * b.0, self.p * b.1)
    }
}

/// [`Assembly::hold`](super::Assembly::hold) for the sticking elements `stuck`.
fn hold(elements: &[Element], mass: &[f64], stuck: &[usize], forces: &mut [f64]) {
    if stuck.is_empty() {
        return;
    }
    let n = mass.len();
    // M^-1 Q, the free accelerations (the static loads cancel gravity)
    let mut acc = vec![0.0; n];
    for (i, (e, f)) in elements.iter().zip(forces.iter()).enumerate() {
        if stuck.contains(&i) {
            continue;
        }
        for (k, a) in acc.iter_mut().enumerate() {
            *a -= e.j[k] * (f - e.f0) / mass[k];
        }
    }
    let rates: Vec<f64> = (stuck.iter())
        .map(|&s| (0..n).map(|k| constraint(&elements[s])[k] * acc[k]).sum())
        .collect();
    let Some(s) = gram_inverse(elements, stuck, mass) else {
        return;
    };
    for (a, &ea) in stuck.iter().enumerate() {
        forces[ea] = (0..stuck.len()).map(|b| s[(a, b)] * rates[b]).sum();
    }
}

/// Elements that hold motions (friction, continuous skyhook and groundhook) but could not
/// hold them all at once: a friction element along a motion the ones above it already fix
/// (two in parallel between the same points), a hook point whose velocity the holding
/// elements above it already fix (a fourth corner of a body with heave, pitch and roll), or a
/// hook and a friction element between the same points (their forces act along one line).
/// While both hold, the forces that hold them would be undetermined. Refused, naming the
/// element.
pub(super) fn check(elements: &[Element], mass: &[f64]) -> Result<()> {
    let mut seen: Vec<usize> = Vec::new();
    for (i, e) in elements.iter().enumerate() {
        if e.kind != ElementKind::Friction && (e.hook.is_none() || e.clock.is_some()) {
            continue;
        }
        seen.push(i);
        // independent in the M^-1 metric: G's smallest singular value well above rounding of
        // its largest entry (for friction alone G is symmetric positive definite: its
        // eigenvalues, and its largest entry on its diagonal)
        let g = gram(elements, &seen, mass);
        let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let smallest = g
            .singular_values()
            .iter()
            .fold(f64::INFINITY, |m, v| m.min(*v));
        if smallest > 1e-9 * scale {
            continue;
        }
        let others = seen[..seen.len() - 1]
            .iter()
            .map(|&o| elements[o].name.as_str())
            .collect::<Vec<_>>()
            .join("`, `");
        let why = if seen
            .iter()
            .all(|&o| elements[o].kind == ElementKind::Friction)
        {
            format!(
                "friction `{}` acts along a motion the friction elements above it (`{others}`) already hold: while they stick, the forces between them are undetermined; join them into one element",
                e.name
            )
        } else {
            format!(
                "{} `{}` cannot hold its motion independently of the elements above it that hold theirs (`{others}`): a hook point whose velocity they already fix (at most one held point per degree of freedom of a body), or a hook and a friction element between the same points; while both hold, their forces are undetermined",
                e.kind.name(),
                e.name
            )
        };
        return Err(Error::InvalidModel {
            field: format!("elements[{i}]"),
            why,
        });
    }
    Ok(())
}

/// How element `e`'s rate follows friction element `f`'s: `Some(1.0)` or `Some(-1.0)` when
/// they join the same points (the same or the opposite way round), else `None`.
pub(super) fn beside(e: &Element, f: &Element) -> Option<f64> {
    if !(e.road.is_empty() && f.road.is_empty()) {
        None
    } else if e.j == f.j {
        Some(1.0)
    } else if e.j == -&f.j {
        Some(-1.0)
    } else {
        None
    }
}

/// Whether local guard `l` of element `e` is the zero of a rate that sticking friction `f`
/// holds at zero (a damper beside it with a breakpoint at zero velocity): it cannot cross
/// while `f` sticks, where rounding alone would make it chatter, so it is not watched then.
pub(super) fn tied(e: &Element, l: usize, f: &Element) -> bool {
    let g = &e.guards[l];
    f.kind == ElementKind::Friction
        && g.on == super::GuardOn::Rate
        && g.offset == 0.0
        && beside(e, f).is_some()
}
