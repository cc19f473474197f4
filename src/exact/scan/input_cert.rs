//! The certificate of a mode with a piecewise-polynomial forcing (a road profile): the
//! exponential sum's bounds with the input's share added ([`InputCert`]), and the modal
//! coordinates at the start of a step between two knots.

use super::*;

/// `|w''| <= G (|w''(0)| + H max |beta''|)` with `G = max(1, exp(Re lambda H))`, and the third
/// derivative the same with `beta'''`. These are the bounds of the exponential sum's
/// certificate (`ExpSum::certify`) with the input's share added; there is no division by
/// `lambda`, so small eigenvalues need no care.
#[derive(Debug, Clone)]
pub(crate) struct InputCert<const N: usize> {
    /// The mode's modal data, exponential forcing terms and watched guards (their constant,
    /// linear and exponential time terms folded in).
    pub(crate) fm: CertifiedMode<N>,
    /// The piecewise-polynomial part of each watched guard's time term (aligned with
    /// `fm.guards`; no terms when the guard has none).
    pub(crate) guard_input: Vec<crate::model::Forcing<1>>,
    /// The forcing's piecewise-polynomial terms: signal, derivative order and the modal
    /// coordinates `V^-1 b` of the vector `b` it multiplies.
    pub(crate) inputs: Vec<(
        std::sync::Arc<crate::model::Profile>,
        u32,
        nalgebra::SVector<Complex64, N>,
    )>,
    /// The forcing's polynomial terms `b t^p` (p <= 3): `p` and `V^-1 b`.
    pub(crate) poly: Vec<(u32, nalgebra::SVector<Complex64, N>)>,
    /// `|cv_k|` of each watched guard (aligned with `fm.guards`; zero for the partner of a
    /// conjugate pair).
    pub(crate) cv_abs: Vec<[f64; N]>,
}

impl<const N: usize> InputCert<N> {
    /// The modal coordinates `gamma_j = V^-1 G_j` of the piecewise-polynomial forcing's
    /// Taylor coefficients about `t` (valid up to the next knot).
    pub(super) fn modal_input(&self, t: f64) -> [nalgebra::SVector<Complex64, N>; 4] {
        let mut gam = [nalgebra::SVector::<Complex64, N>::zeros(); 4];
        for (signal, order, vb) in &self.inputs {
            let c = crate::model::profile::differentiate(&signal.taylor(t), *order);
            for (gj, &cj) in gam.iter_mut().zip(&c) {
                if cj != 0.0 {
                    *gj += vb * Complex64::new(cj, 0.0);
                }
            }
        }
        for &(p, ref vb) in &self.poly {
            // t^p = (t0 + s)^p = sum_j binom(p, j) t0^(p-j) s^j
            let mut binom = 1.0;
            for (j, gj) in gam.iter_mut().enumerate().take(p as usize + 1) {
                *gj += vb * Complex64::new(binom * t.powi(p as i32 - j as i32), 0.0);
                binom = binom * (p as usize - j) as f64 / (j + 1) as f64;
            }
        }
        gam
    }

    /// The certified length of a step from `(t, x)` of at most `h` (which must not reach past
    /// the next knot of any signal): `(length, certified)`; when a guard has no certificate,
    /// `(h, false)`. `rate(id, s)` gives guard `id`'s first and second time derivatives at
    /// offset `s`, for the rare cut at a turning point.
    pub(crate) fn certified_length(
        &self,
        t: f64,
        x: &crate::model::State<N>,
        h: f64,
        rate: impl Fn(usize, f64) -> (f64, f64),
    ) -> (f64, bool) {
        let fm = &self.fm;
        let p = fm.point(t, x);
        let coords = self.coordinates(&p, &self.modal_input(t), h);
        let mut len = h;
        for ((g, gi), acv) in fm.guards.iter().zip(&self.guard_input).zip(&self.cv_abs) {
            let (d, m, m2, m3) = self.start(g, gi, acv, t, &p, &coords, h);
            let u = match certify_from(d, m, m2, m3, len, fm.floor) {
                Certificate::AtMostOne(u) => u,
                Certificate::Turning(u) => cut_at_turning(|s| rate(g.id, s), d[1], ROUND * m[1], u),
                Certificate::None => 0.0,
            };
            if u < MIN_CERTIFIED * fm.floor {
                return (h, false);
            }
            len = len.min(u);
        }
        (len, true)
    }

    /// Per eigenvalue (partners of a conjugate pair skipped), the modal coordinate's value and
    /// first three derivatives at the start of a step from `p` with modal input coefficients
    /// `gam`, the rounding scales of the first three, and the bounds on the second and third
    /// derivatives over `[0, h]` (see [`InputCert`]): shared by every guard.
    pub(super) fn coordinates(
        &self,
        p: &CertifiedPoint<N>,
        gam: &[nalgebra::SVector<Complex64, N>; 4],
        h: f64,
    ) -> [Coordinate; N] {
        let fm = &self.fm;
        std::array::from_fn(|k| {
            if fm.mult[k] == 0.0 {
                return Coordinate::default();
            }
            let (l, z) = (fm.lambda[k], p.z[k]);
            let gk = [gam[0][k], gam[1][k], gam[2][k], gam[3][k]];
            let w1 = l * z + gk[0];
            let w2 = l * w1 + gk[1];
            let w3 = l * w2 + gk[2] * 2.0;
            let al = fm.w_hom[k][1] / fm.w_hom[k][0];
            let gm = gk.map(abs);
            let r0 = abs(z);
            let r1 = al * r0 + gm[0];
            let grow = fm.w_hom[k][0];
            Coordinate {
                w: [z, w1, w2],
                round: [r0, r1, al * r1 + gm[1]],
                // max |beta''| = 2 |gamma_2| + 6 h |gamma_3|, max |beta'''| = 6 |gamma_3|.
                b2: grow * (abs(w2) + h * (2.0 * gm[2] + 6.0 * h * gm[3])),
                b3: grow * (abs(w3) + h * 6.0 * gm[3]),
            }
        })
    }

    /// `g, g', g''` of guard `g` at the start `(t, p)` of a step, the magnitude sums of their
    /// terms, and the bounds on the second and third derivatives over `[0, h]` (see
    /// [`InputCert`]), from the shared per-coordinate data and `acv = |cv_k|`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn start(
        &self,
        g: &CertifiedGuard<N>,
        gi: &crate::model::Forcing<1>,
        acv: &[f64; N],
        t: f64,
        p: &CertifiedPoint<N>,
        coords: &[Coordinate; N],
        h: f64,
    ) -> ([f64; 3], [f64; 3], f64, f64) {
        let fm = &self.fm;
        let q = if gi.input.is_empty() {
            [0.0; 4]
        } else {
            gi.input_taylor(t).map(|v| v[0])
        };
        let b = [g.d + g.e * t + q[0], g.e + q[1], q[2], q[3]];
        let mut d = [b[0], b[1], 2.0 * b[2]];
        let mut m = [b[0].abs(), b[1].abs(), 2.0 * b[2].abs()];
        let mut m2 = 2.0 * b[2].abs() + 6.0 * b[3].abs() * h;
        let mut m3 = 6.0 * b[3].abs();
        for ((c, cv), &a) in coords.iter().zip(&g.cv).zip(acv) {
            if a == 0.0 {
                continue;
            }
            for n in 0..3 {
                d[n] += (cv * c.w[n]).re;
                m[n] += a * c.round[n];
            }
            m2 += a * c.b2;
            m3 += a * c.b3;
        }
        let forced = (0..fm.n_terms).map(|j| (g.cc[j] * p.ph[j], fm.mu[j], fm.w_forced[j]));
        add_terms(forced, &mut d, &mut m, (&mut m2, &mut m3));
        (d, m, m2 * BOUND_SLACK, m3 * BOUND_SLACK)
    }
}

/// One modal coordinate at the start of a step of a mode with a piecewise-polynomial forcing
/// (see [`InputCert::coordinates`]).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Coordinate {
    /// The value and first two derivatives.
    w: [Complex64; 3],
    /// Their rounding scales.
    round: [f64; 3],
    /// Bounds on the second and third derivatives over the step.
    b2: f64,
    b3: f64,
}
