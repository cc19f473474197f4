//! Coulomb friction's sticking phase. While friction elements stick, the points each one
//! joins move together: the forces that hold them are those that keep their extension rates
//! at zero, `F = W (A x + f)` with `W = (J M^-1 J^T)^-1 C^T` (`J` the sticking elements'
//! deflection rows, `C^T x` their rates), linear in the state and the input. The flow of such
//! a mode is the free flow with those forces added, `dx/dt = P (A x + f)`, `P = I + B W`
//! (`B` the columns the forces enter by): linear again, so every integrator, the exact one
//! included, runs it like any other mode. Each sticking element's holding force, minus or
//! plus its static force, is a guard of the mode (its breakaway). The derivation:
//! `docs/vehicle-model.md`, *Friction*.

use nalgebra::{Complex, DMatrix, SMatrix};

use super::elements::STICK;
use super::{Element, ElementKind, VehicleMode, regime_of};
use crate::error::{Error, Result};
use crate::model::State;
use crate::model::pwl::{Forcing, InputTerm, LinearGuard};

impl super::Assembly {
    /// The sticking friction elements of `mode`, by index.
    pub(super) fn stuck(&self, mode: VehicleMode) -> smallvec::SmallVec<[usize; 4]> {
        (self.frictions.iter().copied())
            .filter(|&i| regime_of(&self.elements[i], mode) == STICK)
            .collect()
    }

    /// The holding forces of the elements sticking in `mode` from the forces of all the
    /// others (`forces`, every element's, the sticking ones' entries overwritten): each
    /// sticking element's force is the one that keeps its rate at zero against the others'
    /// generalised forces, `G F = J M^-1 Q`. Nothing to do (and no work) without friction.
    pub(super) fn hold(&self, mode: VehicleMode, forces: &mut [f64]) {
        if self.frictions.is_empty() {
            return;
        }
        hold(&self.elements, &self.mass, &self.stuck(mode), forces);
    }
}

/// `G = J M^-1 J^T` of the elements `which`.
fn gram(elements: &[Element], which: &[usize], mass: &[f64]) -> DMatrix<f64> {
    let k = which.len();
    DMatrix::<f64>::from_fn(k, k, |a, b| {
        let (ja, jb) = (&elements[which[a]].j, &elements[which[b]].j);
        (0..mass.len()).map(|i| ja[i] * jb[i] / mass[i]).sum()
    })
}

/// The inverse of [`gram`] (`None` when singular to rounding).
fn gram_inverse(elements: &[Element], which: &[usize], mass: &[f64]) -> Option<DMatrix<f64>> {
    gram(elements, which, mass).try_inverse()
}

/// The holding forces of the sticking elements of one mode as linear forms of the free flow.
pub(super) struct Holding<const N: usize> {
    /// Per sticking element, `W_a`: its holding force is `W_a . (A x + f)`.
    rows: Vec<State<N>>,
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
                    let jb = &elements[stuck[b]].j;
                    for i in 0..n {
                        w[n + i] += s[(a, b)] * jb[i];
                    }
                }
                w
            })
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
        Holding { rows, p }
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

    /// The holding force of sticking element `a` (its place in the list) as a guard
    /// `F_a(t, x) + offset`, from the free matrix and forcing.
    pub(super) fn guard(
        &self,
        a: usize,
        m: &SMatrix<f64, N, N>,
        f: &Forcing<N>,
        offset: f64,
    ) -> LinearGuard<N> {
        let w = &self.rows[a];
        let mut g = LinearGuard::affine(m.transpose() * w, offset);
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
        .map(|&s| (0..n).map(|k| elements[s].j[k] * acc[k]).sum())
        .collect();
    let Some(s) = gram_inverse(elements, stuck, mass) else {
        return;
    };
    for (a, &ea) in stuck.iter().enumerate() {
        forces[ea] = (0..stuck.len()).map(|b| s[(a, b)] * rates[b]).sum();
    }
}

/// Friction elements that cannot stick together: one whose motion the ones above it already
/// fix (two in parallel between the same points, say) would leave the forces that hold them
/// undetermined. Refused, naming the element.
pub(super) fn check(elements: &[Element], mass: &[f64]) -> Result<()> {
    let mut seen: Vec<usize> = Vec::new();
    for (i, e) in elements.iter().enumerate() {
        if e.kind != ElementKind::Friction {
            continue;
        }
        seen.push(i);
        // independent in the M^-1 metric: G's smallest pivot well above rounding of its
        // diagonal
        let g = gram(elements, &seen, mass);
        let scale = g.diagonal().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let smallest = g
            .symmetric_eigenvalues()
            .iter()
            .fold(f64::INFINITY, |m, v| m.min(*v));
        if smallest.is_nan() || smallest <= 1e-9 * scale {
            let others: Vec<&str> = seen[..seen.len() - 1]
                .iter()
                .map(|&o| elements[o].name.as_str())
                .collect();
            return Err(Error::InvalidModel {
                field: format!("elements[{i}]"),
                why: format!(
                    "friction `{}` acts along a motion the friction elements above it (`{}`) already hold: while they stick, the forces between them are undetermined; join them into one element",
                    e.name,
                    others.join("`, `")
                ),
            });
        }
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
    g.on_rate && g.offset == 0.0 && beside(e, f).is_some()
}
