//! Relative coordinates for stiff elements.
//!
//! A vehicle's state-space matrix sums every element's stiffness into the entries of the
//! degrees of freedom it moves. Where a stiff element (a 1e12 N/m spring between body and
//! wheel) and a soft one (the 190 kN/m tyre under the wheel) share an entry, `f64` keeps the
//! soft rate only to `eps` times the ratio of the two (1e-9 of itself for those two), and the
//! slow motion the soft element governs is computed with that error: a quarter car's state
//! 1e-8 off a 50-digit reference after 0.2 s, and 14 of 931 damper switches lost.
//!
//! In coordinates where each stiff element's extension is a degree of freedom of its own
//! (`q = P r`, `r_p = j . q` for the element's deflection row `j` and a pivot `p` on which
//! `j` is `±1`), the same matrix is assembled element by element, `P^-1 M^-1 K P =
//! sum_e k_e (P^-1 M^-1 j_e)(j_e^T P)`, and the stiff element's row `j^T P` is the unit vector
//! of its own coordinate, exactly: it no longer meets the soft elements in any entry but its
//! own coordinate's column, where only its own rate is large. `P` and `P^-1` hold `±1` and the
//! deflection rows' own entries, so moving between the coordinates rounds no more than the
//! state's representation does. The exact integrator decomposes this matrix
//! ([`PiecewiseLinear::coordinates`](crate::model::PiecewiseLinear::coordinates)).

use nalgebra::{DMatrix, DVector, SMatrix};

use super::{Element, VehicleMode, regime_of};
use crate::model::Coordinates;

/// An element between two bodies at least this many times stiffer than the vehicle's
/// softest element gets its extension as a coordinate of its own. Below it the state-space
/// matrix holds the soft rates to `1e4 eps` (2e-12) or better, and a vehicle's matrix is the
/// one it always was.
pub const RELATIVE_STIFFNESS: f64 = 1e4;

/// The change of coordinates `q = P r` of a vehicle with stiff elements.
#[derive(Debug, Clone)]
pub(super) struct Relative {
    /// `P`.
    p: DMatrix<f64>,
    /// `P^-1`.
    p_inv: DMatrix<f64>,
    /// Per stiff element taken: (element, pivot degree of freedom).
    pub(super) pivots: Vec<(usize, usize)>,
}

impl Relative {
    /// The coordinates for `elements` (with their stiffest regime's rate), or `None` when no
    /// element between bodies is [`RELATIVE_STIFFNESS`] times stiffer than the softest.
    ///
    /// Elements are taken stiffest first; each needs a pivot, a degree of freedom on which its
    /// deflection row is `±1`, that no element taken before moves and that moves none of
    /// theirs (the lightest such degree of freedom: the wheel of a body-to-wheel spring). An
    /// element with no pivot keeps the coordinates as they are.
    pub(super) fn of(elements: &[Element], mass: &[f64]) -> Option<Self> {
        let n = mass.len();
        let rate = Element::stiffness;
        let softest = elements
            .iter()
            .map(rate)
            .filter(|&k| k > 0.0)
            .fold(f64::INFINITY, f64::min);
        let mut stiff: Vec<usize> = (0..elements.len())
            .filter(|&i| {
                elements[i].road.is_empty() && rate(&elements[i]) >= RELATIVE_STIFFNESS * softest
            })
            .collect();
        stiff.sort_by(|&a, &b| rate(&elements[b]).total_cmp(&rate(&elements[a])));
        let mut pivots: Vec<(usize, usize)> = Vec::new();
        for ei in stiff {
            let j = &elements[ei].j;
            if pivots.iter().any(|&(_, p)| j[p] != 0.0) {
                continue;
            }
            let pivot = (0..n)
                .filter(|&i| j[i].abs() == 1.0)
                .filter(|&i| pivots.iter().all(|&(e, _)| elements[e].j[i] == 0.0))
                .min_by(|&a, &b| mass[a].total_cmp(&mass[b]));
            if let Some(p) = pivot {
                pivots.push((ei, p));
            }
        }
        if pivots.is_empty() {
            return None;
        }
        // r = P^-1 q: the pivot's coordinate is the element's deflection j . q, the others
        // are the degrees of freedom themselves. Each pivot row of P inverts its own: with
        // j_p = ±1 and no other pivot in j, q_p = j_p (r_p - sum_{i != p} j_i r_i).
        let mut p = DMatrix::<f64>::identity(n, n);
        let mut p_inv = DMatrix::<f64>::identity(n, n);
        for &(ei, piv) in &pivots {
            let j = &elements[ei].j;
            for i in 0..n {
                p_inv[(piv, i)] = j[i];
                p[(piv, i)] = if i == piv { j[piv] } else { -j[piv] * j[i] };
            }
        }
        Some(Relative { p, p_inv, pivots })
    }

    /// `P^T v`: a deflection row `j` in the new coordinates (the deflection is `j . q =
    /// (P^T j) . r`; a stiff element's is the unit vector of its coordinate), or a generalised
    /// force in them.
    pub(super) fn row(&self, v: &DVector<f64>) -> DVector<f64> {
        self.p.transpose() * v
    }

    /// `P r`: the degrees of freedom from the new coordinates.
    pub(super) fn state(&self, r: &DVector<f64>) -> DVector<f64> {
        &self.p * r
    }

    /// `mode`'s matrix in the coordinates `y = (r, dr/dt)`, `x = T y` with `T = diag(P, P)`,
    /// assembled element by element.
    pub(super) fn coordinates<const N: usize>(
        &self,
        elements: &[Element],
        mass: &[f64],
        mode: VehicleMode,
    ) -> Coordinates<N> {
        let n = N / 2;
        let mut k = DMatrix::<f64>::zeros(n, n);
        let mut c = DMatrix::<f64>::zeros(n, n);
        for e in elements {
            let law = e.laws[regime_of(e, mode)];
            let u = &self.p_inv * DVector::<f64>::from_fn(n, |i, _| e.j[i] / mass[i]);
            let w = e.j.transpose() * &self.p;
            if law.k != 0.0 {
                k += (&u * law.k) * &w;
            }
            if law.c != 0.0 {
                c += (&u * law.c) * &w;
            }
        }
        let mut a = SMatrix::<f64, N, N>::zeros();
        let mut t = SMatrix::<f64, N, N>::zeros();
        let mut t_inv = SMatrix::<f64, N, N>::zeros();
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -k[(i, j)];
                a[(n + i, n + j)] = -c[(i, j)];
                for (m, half) in [(&mut t, &self.p), (&mut t_inv, &self.p_inv)] {
                    m[(i, j)] = half[(i, j)];
                    m[(n + i, n + j)] = half[(i, j)];
                }
            }
        }
        Coordinates {
            t,
            t_inv,
            matrix: a,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::model::Declare;
    use crate::model::vehicle::{HarmonicRoad, Vehicle, VehicleMode, presets};
    use crate::model::{PiecewiseLinear, State};

    fn car(k: f64) -> crate::model::Declared<Vehicle<4>, 4> {
        let mut spec = presets::preset("quarter-car-stops").expect("preset");
        let spring = spec.elements.iter_mut().find(|e| e.name == "spring");
        spring.expect("spring").stiffness = Some(k);
        let road = HarmonicRoad {
            amplitude: 0.02,
            freq_hz: 1.5,
        };
        Vehicle::<4>::system(&spec, road).expect("vehicle")
    }

    /// A soft vehicle keeps its own coordinates; a 1e12 N/m spring gets its extension as a
    /// coordinate, `T` and `T^-1` exact inverses of small integers, and the matrix in them the
    /// mode's matrix with the tyre's rate held exactly beside the spring's.
    #[test]
    fn a_stiff_spring_gets_its_extension_as_a_coordinate() {
        let soft = car(22000.0);
        assert!(soft.description().relative_elements().is_empty());
        let stiff = car(1e12);
        let v = stiff.description();
        assert_eq!(v.relative_elements(), vec![0]);
        for mode in (0..v.mode_count() as u32).map(VehicleMode) {
            let c = stiff.coordinates(mode).expect("coordinates");
            assert_eq!(c.t * c.t_inv, nalgebra::SMatrix::<f64, 4, 4>::identity());
            assert!(
                c.t.iter()
                    .chain(c.t_inv.iter())
                    .all(|v| v.fract() == 0.0 && v.abs() <= 1.0)
            );
            // y = (zb, zb - zw, vb, vb - vw): the extension rate's row has the tyre's rate on
            // the body's displacement, exactly kt / mw, where A holds (k + kt) / mw rounded.
            let (mw, kt) = (45.0, 190000.0);
            let contact = v.regime_name(4, mode) == "contact";
            assert_eq!(c.matrix[(3, 0)], if contact { kt / mw } else { 0.0 });
            assert_eq!(c.matrix[(2, 0)], 0.0);
            let back = c.t * c.matrix * c.t_inv;
            let a = stiff.matrix(mode);
            for i in 0..4 {
                let scale = (0..4).map(|j| a[(i, j)].abs()).fold(0.0, f64::max);
                for j in 0..4 {
                    assert!((back[(i, j)] - a[(i, j)]).abs() <= 4.0 * f64::EPSILON * scale);
                }
            }
            // the state at rest is the origin in either coordinates
            assert_eq!(c.t_inv * State::<4>::zeros(), State::<4>::zeros());
        }
    }

    /// The static forces of a stiff spring are the weights it carries, to rounding of the
    /// weights (a difference of the two static displacements gave them to 7e-11 of
    /// themselves).
    #[test]
    fn a_stiff_springs_static_force_is_the_weight_it_carries() {
        let stiff = car(1e12);
        let f = stiff.description().static_forces();
        let g = crate::model::vehicle::STANDARD_GRAVITY;
        assert_eq!(f[0], -400.0 * g);
    }
}
