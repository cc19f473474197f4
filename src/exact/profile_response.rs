//! The closed-form response to a piecewise-polynomial forcing (road profiles).
//!
//! Between two knots the piecewise part of the forcing is a cubic in the offset from the
//! step's start ([`Forcing::input_taylor`], the mode's constant and polynomial terms folded
//! in); its response from a zero state is `sum_j Psi_j(s) G_j` with
//! `Psi_j(s) = integral_0^s exp(A (s - r)) r^j dr`, by `phi` functions in modal form and by a
//! block exponential for a defective matrix; for the step lengths met most, precomputed as
//! matrix `phi` functions ([`phi_functions`](super::matrix::phi_functions)). The
//! derivation: `docs/exact-integrator.md`, "The response to a road profile".

use nalgebra::{DMatrix, SMatrix, SVector};

use crate::model::{Forcing, State};
use crate::numeric::Complex64;

/// The weights of `G_0..G_3` on the forcing's directions (see [`InputForm::weights`]).
pub(crate) type Weights = smallvec::SmallVec<[[f64; 4]; 16]>;

/// Precomputed propagators of one step length `h`.
#[derive(Debug, Clone)]
pub(crate) struct Propagator<const N: usize> {
    pub h: f64,
    /// `exp(A h)`.
    pub phi: SMatrix<f64, N, N>,
    /// `Psi_j(h)`, j = 0..=3.
    pub psi: [SMatrix<f64, N, N>; 4],
    /// `Psi_j(h) d` for each direction `d` of the forcing ([`InputForm::directions`]), when
    /// there are fewer directions than states (else empty, and
    /// [`InputForm::matched_response`] takes `psi`).
    pub psi_dirs: Vec<[State<N>; 4]>,
}

/// Readings at one offset inside a step are counted this many times before the propagators
/// over that offset are computed (one matrix phi-function evaluation: on the full car's 22
/// states, 1.7 million instructions, about two hundred readings by the modal form).
pub const LEARN_AFTER: u32 = 32;

/// Most offsets of one mode with learnt propagators (each holds five `N x N` matrices).
pub const MAX_LEARNT: usize = 8;

/// Most offsets counted at once; when full, the least seen (the oldest of those) is
/// forgotten.
const MAX_CANDIDATES: usize = 16;

/// Propagators over the offsets inside a step at which grid rows recur, learnt as they are
/// met: a uniform grid against a road's uniform knots meets a few offsets from each knot
/// over and over (a 1 ms grid against 2.5 ms knots: 0.5, 1, 1.5 and 2 ms). A reading there
/// is then `Phi(s) x0 + sum_j Psi_j(s) G_j`, as a step of that length
/// ([`InputForm::matched_response`]), instead of a modal transform and the phi functions of
/// every eigenvalue. Bounded: at most [`MAX_LEARNT`] offsets and [`MAX_CANDIDATES`] counts.
#[derive(Debug, Default)]
pub(crate) struct Recurring<const N: usize> {
    inner: std::sync::Mutex<RecurringTable<N>>,
}

#[derive(Debug, Clone, Default)]
struct RecurringTable<const N: usize> {
    /// Offsets counted, and how often each was read.
    candidates: Vec<(f64, u32)>,
    learnt: Vec<std::sync::Arc<Propagator<N>>>,
    /// A build failed (a propagator overflowed): nothing more is learnt.
    refused: bool,
}

impl<const N: usize> Clone for Recurring<N> {
    fn clone(&self) -> Self {
        Recurring {
            inner: std::sync::Mutex::new(self.table().clone()),
        }
    }
}

impl<const N: usize> Recurring<N> {
    fn table(&self) -> std::sync::MutexGuard<'_, RecurringTable<N>> {
        // (the table holds no invariant a panic elsewhere could break)
        self.inner
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The propagators learnt for an offset within `tol` of `s`; else `s` is counted, and
    /// `build(s)` gives its propagators on the [`LEARN_AFTER`]th reading (`None` until then,
    /// when [`MAX_LEARNT`] offsets are learnt, or when `build` fails: then nothing more is
    /// learnt).
    pub fn get_or_learn(
        &self,
        s: f64,
        tol: f64,
        build: impl FnOnce(f64) -> Option<Propagator<N>>,
    ) -> Option<std::sync::Arc<Propagator<N>>> {
        let near = |x: f64| (x - s).abs() <= tol;
        let mut table = self.table();
        if let Some(p) = table.learnt.iter().find(|p| near(p.h)) {
            return Some(p.clone());
        }
        if table.learnt.len() >= MAX_LEARNT || table.refused {
            return None;
        }
        match table.candidates.iter().position(|c| near(c.0)) {
            Some(i) if table.candidates[i].1 + 1 >= LEARN_AFTER => {
                let (h, _) = table.candidates.remove(i);
                drop(table);
                // (built outside the lock; another thread may have built it meanwhile)
                let built = build(h);
                let mut table = self.table();
                let Some(p) = built.map(std::sync::Arc::new) else {
                    table.refused = true;
                    return None;
                };
                if let Some(q) = table.learnt.iter().find(|q| near(q.h)) {
                    return Some(q.clone());
                }
                if table.learnt.len() < MAX_LEARNT {
                    table.learnt.push(p.clone());
                }
                Some(p)
            }
            Some(i) => {
                table.candidates[i].1 += 1;
                None
            }
            None => {
                if table.candidates.len() >= MAX_CANDIDATES {
                    // forget the least seen, the oldest of those (offsets met once, after
                    // events, make way for each other before a recurring one)
                    let least = (table.candidates.iter().enumerate())
                        .min_by_key(|(i, c)| (c.1, *i))
                        .map_or(0, |(i, _)| i);
                    table.candidates.remove(least);
                }
                table.candidates.push((s, 1));
                None
            }
        }
    }

    /// How many offsets have learnt propagators.
    #[cfg(test)]
    pub fn learnt(&self) -> usize {
        self.table().learnt.len()
    }
}

/// The piecewise-polynomial part of a mode's forcing.
#[derive(Debug, Clone)]
pub(crate) struct InputForm<const N: usize> {
    /// The forcing's own polynomial terms `Re(c) t^p` (p <= 3), folded into `G`.
    poly: Vec<(u32, State<N>)>,
    /// The directions of the piecewise-polynomial part: each input term's vector, then each
    /// polynomial term's. `G_j = sum_d d w_dj` ([`weights`](Self::weights)), so that a
    /// product by a fixed matrix can be taken of the directions once, when they are fewer
    /// than the states.
    dirs: Vec<State<N>>,
    /// Whether every exponential-polynomial term was folded (the forcing is then piecewise
    /// polynomial throughout and a matched step is `phi x0 + sum psi_j G_j`).
    pub all_polynomial: bool,
    pub props: Vec<Propagator<N>>,
}

/// `1 / k!`.
#[cfg(test)]
fn inv_fact(k: usize) -> f64 {
    (1..=k).fold(1.0, |acc, i| acc / i as f64)
}

/// `1 / (4 + i)!` for i = 0..SERIES: the series of `phi_4` (20 terms: `2^20 / 24!` is 0.04
/// ulps of `1/24`).
const SERIES: usize = 20;
const PHI4_SERIES: [f64; SERIES] = {
    let mut c = [0.0; SERIES];
    let mut f = 24.0;
    let mut i = 0;
    while i < SERIES {
        c[i] = 1.0 / f;
        f *= (i + 5) as f64;
        i += 1;
    }
    c
};

/// `phi_1(z) .. phi_4(z)`, given `e = exp(z)`. For `|z| < 2`, `phi_4` by its series and the
/// others by the stable backward recurrence `phi_k = z phi_(k+1) + 1/k!`; beyond, forward from
/// `phi_1 = (e - 1)/z`. The series takes terms enough for `|z|^n / (n + 4)!` below half an
/// ulp of `phi_4(0) = 1/24` at the top of each band of `|z|` (8 up to 1/16, 11 up to 1/4, 13
/// up to 1/2, 16 up to 1, 20 up to 2). The forward recurrence divides by `z` four times and
/// loses up to `4! / |z|^4` of `phi_4`'s precision: against 40-digit values, 12 ulps at
/// `|z| = 1` where it took over before, and 10 ulps at `|z| = 1/16` from a series cut at 7
/// terms; now at most 1.3 ulps on the series, 3.4 on the recurrence at `|z| = 2.7` (unit
/// test `phi_functions_match_40_digit_values`).
pub(crate) fn phis(z: Complex64, e: Complex64) -> [Complex64; 4] {
    let r2 = z.norm_sqr();
    if r2 < 4.0 {
        let n = if r2 < 1.0 / 256.0 {
            8
        } else if r2 < 1.0 / 16.0 {
            11
        } else if r2 < 0.25 {
            13
        } else if r2 < 1.0 {
            16
        } else {
            SERIES
        };
        let mut p4 = Complex64::new(0.0, 0.0);
        for &c in PHI4_SERIES[..n].iter().rev() {
            p4 = p4 * z + c;
        }
        let p3 = z * p4 + 1.0 / 6.0;
        let p2 = z * p3 + 0.5;
        let p1 = z * p2 + 1.0;
        [p1, p2, p3, p4]
    } else {
        let p1 = (e - 1.0) / z;
        let p2 = (p1 - 1.0) / z;
        let p3 = (p2 - 0.5) / z;
        let p4 = (p3 - 1.0 / 6.0) / z;
        [p1, p2, p3, p4]
    }
}

impl<const N: usize> InputForm<N> {
    /// Split `forcing`: returns the form and the exponential-polynomial terms that stay with
    /// the modal or augmented formulation.
    pub fn split(forcing: &Forcing<N>) -> (Self, Forcing<N>) {
        let mut rest = Forcing::none();
        let mut poly = Vec::new();
        for t in &forcing.terms {
            if t.rate == Complex64::new(0.0, 0.0) && t.power <= 3 {
                poly.push((t.power, t.coeff.map(|c| c.re)));
            } else {
                rest.terms.push(*t);
            }
        }
        let all_polynomial = rest.terms.is_empty();
        let dirs = (forcing.input.iter().map(|i| i.coeff))
            .chain(poly.iter().map(|&(_, c)| c))
            .collect();
        (
            InputForm {
                poly,
                dirs,
                all_polynomial,
                props: Vec::new(),
            },
            rest,
        )
    }

    /// Precompute the propagators of step length `h` (ignored if not finite and > 0).
    pub fn precompute(&mut self, a: &SMatrix<f64, N, N>, h: f64) {
        if !(h.is_finite() && h > 0.0) || self.props.iter().any(|p| p.h == h) {
            return;
        }
        if let Some(p) = self.propagator(a, h) {
            self.props.push(p);
        }
    }

    /// The propagators over a length `h` (finite and > 0) of the mode with matrix `a`, by the
    /// matrix phi functions of `a h`; `None` when one overflows.
    pub fn propagator(&self, a: &SMatrix<f64, N, N>, h: f64) -> Option<Propagator<N>> {
        let [phi, f1, f2, f3, f4] = super::matrix::phi_functions(&(a * h));
        // Psi_j(h) = j! h^(j+1) phi_(j+1)(A h)
        let psi = [
            f1 * h,
            f2 * (h * h),
            f3 * (2.0 * h * h * h),
            f4 * (6.0 * h * h * h * h),
        ];
        if !phi
            .iter()
            .chain(psi.iter().flatten())
            .all(|v| v.is_finite())
        {
            return None;
        }
        let psi_dirs = match self.directions() {
            Some(dirs) => dirs
                .iter()
                .map(|d| [psi[0] * d, psi[1] * d, psi[2] * d, psi[3] * d])
                .collect(),
            None => Vec::new(),
        };
        Some(Propagator {
            h,
            phi,
            psi,
            psi_dirs,
        })
    }

    /// `sum_j Psi_j(h) G_j` about `t0` over the matched step `p`: from the weights of `G` on
    /// the forcing's directions ([`weights`](Self::weights)) when `p` holds `Psi_j(h) d`,
    /// else from `G`.
    pub fn matched_response(&self, p: &Propagator<N>, forcing: &Forcing<N>, t0: f64) -> State<N> {
        self.matched_parts(p, forcing, t0, false).0
    }

    /// [`matched_response`](Self::matched_response), and the forcing at `t0 + h`, `sum_j G_j
    /// h^j` (the forcing is piecewise polynomial throughout), from the same coefficients.
    pub fn matched_response_and_forcing(
        &self,
        p: &Propagator<N>,
        forcing: &Forcing<N>,
        t0: f64,
    ) -> (State<N>, State<N>) {
        self.matched_parts(p, forcing, t0, true)
    }

    fn matched_parts(
        &self,
        p: &Propagator<N>,
        forcing: &Forcing<N>,
        t0: f64,
        with_forcing: bool,
    ) -> (State<N>, State<N>) {
        let mut x = State::<N>::zeros();
        let mut f = State::<N>::zeros();
        let h = p.h;
        if p.psi_dirs.is_empty() {
            let g = self.taylor(forcing, t0);
            for (psi, gj) in p.psi.iter().zip(&g) {
                if gj.iter().any(|&v| v != 0.0) {
                    x += psi * gj;
                }
            }
            if with_forcing {
                for gj in g.iter().rev() {
                    f = f * h + gj;
                }
            }
        } else {
            let dirs = self.directions().unwrap_or(&[]);
            for ((pd, wd), d) in p.psi_dirs.iter().zip(&self.weights(forcing, t0)).zip(dirs) {
                for (pdj, &wdj) in pd.iter().zip(wd) {
                    if wdj != 0.0 {
                        x.axpy(wdj, pdj, 1.0);
                    }
                }
                if with_forcing {
                    let wh = ((wd[3] * h + wd[2]) * h + wd[1]) * h + wd[0];
                    f.axpy(wh, d, 1.0);
                }
            }
        }
        (x, f)
    }

    /// The forcing's directions, when they are fewer than the states (a product by a fixed
    /// matrix is then cheaper taken of each direction once than of `G_0..G_3` at every step).
    pub fn directions(&self) -> Option<&[State<N>]> {
        (self.dirs.len() < N).then_some(&self.dirs[..])
    }

    /// The weights `w_dj` of `G_j = sum_d d w_dj` about `t0`, one row per direction
    /// ([`directions`](Self::directions)): an input term's Taylor coefficients, a polynomial
    /// term's `binom(p, j) t0^(p - j)`.
    pub fn weights(&self, forcing: &Forcing<N>, t0: f64) -> Weights {
        let mut out = Weights::new();
        for i in &forcing.input {
            out.push(crate::model::profile::differentiate(
                &i.signal.taylor(t0),
                i.order,
            ));
        }
        for &(p, _) in &self.poly {
            let mut w = [0.0; 4];
            let mut binom = 1.0;
            for (j, wj) in w.iter_mut().enumerate().take(p as usize + 1) {
                *wj = binom * t0.powi(p as i32 - j as i32);
                binom = binom * (p as usize - j) as f64 / (j + 1) as f64;
            }
            out.push(w);
        }
        out
    }

    /// `G_0..G_3` of the piecewise-polynomial part about `t0`.
    pub fn taylor(&self, forcing: &Forcing<N>, t0: f64) -> [State<N>; 4] {
        let mut g = forcing.input_taylor(t0);
        for &(p, c) in &self.poly {
            // t^p = (t0 + s)^p = sum_j binom(p, j) t0^(p-j) s^j
            let mut binom = 1.0;
            for (j, gj) in g.iter_mut().enumerate().take(p as usize + 1) {
                *gj += c * (binom * t0.powi(p as i32 - j as i32));
                binom = binom * (p as usize - j) as f64 / (j + 1) as f64;
            }
        }
        g
    }

    /// The propagator precomputed for a step of length `h` (equal within 8 ulps of the
    /// step's end time: a shift below the resolution of `t`).
    pub fn matched(&self, h: f64, t_end: f64) -> Option<&Propagator<N>> {
        let tol = 8.0 * f64::EPSILON * t_end.abs().max(h);
        self.props.iter().find(|p| (p.h - h).abs() <= tol)
    }

    /// The response at offset `s` from a zero state, in modal form: `g` are the modal
    /// coordinates `V^-1 G_j`.
    /// `conj_of[k]` names an earlier eigenvalue whose conjugate `lambda_k` is (its response
    /// is then that one's conjugate, as `G` is real), or is `usize::MAX`.
    pub fn modal_response(
        lambda: &SVector<Complex64, N>,
        conj_of: &[usize; N],
        v_re: &SMatrix<f64, N, N>,
        v_im: &SMatrix<f64, N, N>,
        g: &[SVector<Complex64, N>; 4],
        s: f64,
    ) -> State<N> {
        let mut e = SVector::<Complex64, N>::zeros();
        for k in 0..N {
            if conj_of[k] == usize::MAX {
                e[k] = (lambda[k] * s).exp();
            }
        }
        let w = Self::modal_coordinates(lambda, conj_of, &e, g, s);
        v_re * w.map(|c| c.re) - v_im * w.map(|c| c.im)
    }

    /// [`modal_response`](Self::modal_response) in modal coordinates, given `e_k =
    /// exp(lambda_k s)` (read only where `conj_of[k]` is `usize::MAX`).
    pub fn modal_coordinates(
        lambda: &SVector<Complex64, N>,
        conj_of: &[usize; N],
        e: &SVector<Complex64, N>,
        g: &[SVector<Complex64, N>; 4],
        s: f64,
    ) -> SVector<Complex64, N> {
        let mut w = SVector::<Complex64, N>::zeros();
        for k in 0..N {
            if conj_of[k] != usize::MAX {
                w[k] = w[conj_of[k]].conj();
                continue;
            }
            let p = phis(lambda[k] * s, e[k]);
            // j! s^(j+1) phi_(j+1)
            let mut sj = s;
            let mut jf = 1.0;
            let mut acc = Complex64::new(0.0, 0.0);
            for j in 0..4 {
                if j > 0 {
                    jf *= j as f64;
                }
                acc += g[j][k] * p[j] * (jf * sj);
                sj *= s;
            }
            w[k] = acc;
        }
        w
    }

    /// The response at offset `s` from a zero state, for any matrix: the exponential of
    /// `[[A, H], [0, J]] s`.
    pub fn augmented_response(a: &SMatrix<f64, N, N>, g: &[State<N>; 4], s: f64) -> State<N> {
        let n = N + 4;
        let mut m = DMatrix::<f64>::zeros(n, n);
        let mut jf = 1.0;
        for j in 0..4 {
            if j > 0 {
                jf *= j as f64;
            }
            for i in 0..N {
                m[(i, N + j)] = g[j][i] * jf * s;
            }
        }
        for i in 0..N {
            for j in 0..N {
                m[(i, j)] = a[(i, j)] * s;
            }
        }
        for j in 1..4 {
            m[(N + j, N + j - 1)] = s;
        }
        let e = super::matrix::expm(&m);
        State::<N>::from_fn(|i, _| e[(i, N)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point `z` and `phi_1(z) .. phi_4(z)`, as (real, imaginary) pairs.
    type PhiCase = ((f64, f64), [(f64, f64); 4]);

    /// `phi_1 .. phi_4` against their series summed to 40 digits (mpmath, `nsum` of
    /// `z^i / (i + k)!`), on every band of `|z|` and both branches: within 4 ulps (the
    /// forward recurrence at `|z| = 2.7` loses about `4! / |z|^4` of its four divisions' and
    /// `exp`'s rounding: 3.4 ulps; the series at most 1.3). Before, 12 ulps at `|z| = 1` and 10
    /// at `|z| = 1/16`.
    // (the references are mpmath's values to 17 digits, as printed)
    #[allow(clippy::excessive_precision)]
    #[test]
    fn phi_functions_match_40_digit_values() {
        #[rustfmt::skip]
        let cases: [PhiCase; 9] = [
            ((0.06, 0.01), [(1.0305916742063712, 0.005204529191949806), (0.51014749845993783, 0.0017175701225071267), (0.16919611049225441, 0.00042681695974304357), (0.042171567333160788, 0.000085021440190594615)]),
            ((-0.0624, 0.0), [(0.96943896126636185, 0.0), (0.48976023611599598, 0.0), (0.16409878019237205, 0.0), (0.041152026831644553, 0.0)]),
            ((0.2, -0.13), [(1.1037416746769384, -0.0742454081971107), (0.53427483305820847, -0.023948399497717979), (0.17518907814314641, -0.0058690966955447211), (0.043364936128589855, -0.0011582749941401985)]),
            ((1.0, 0.0), [(1.7182818284590452, 0.0), (0.71828182845904524, 0.0), (0.21828182845904524, 0.0), (0.051615161792378569, 0.0)]),
            ((-1.2, 0.5), [(0.56509630348845173, 0.1151232953947916), (0.34286750503624481, 0.046925380936109007), (0.12545661800269866, 0.013169106721033602), (0.033157758436259416, 0.0028414770809134215)]),
            ((1.5, 0.7), [(2.0666808994152061, 0.96033782548065434), (0.82929117772236028, 0.25322266738333479), (0.2449608152379105, 0.054500064477864964), (0.056785134303420156, 0.0098336469769805714)]),
            ((1.99, 0.0), [(3.1736350564369681, 0.0), (1.0922789228326473, 0.0), (0.29762759941339059, 0.0), (0.065809513943077351, 0.0)]),
            ((0.0, -1.9), [(0.49805267773021819, -0.69646819308605442), (0.36656220688739708, -0.26418280119462202), (0.13904357957611686, -0.07023041742768575), (0.036963377593518818, -0.014538466889763058)]),
            ((2.5, -1.0), [(3.3388674670360463, -2.7649390893973428), (1.1878769319982702, -0.63082486295962907), (0.3242092679938351, -0.12264623798631759), (0.0712417574212743, -0.020561792226017316)]),
        ];
        for ((re, im), want) in cases {
            let z = Complex64::new(re, im);
            let got = phis(z, z.exp());
            for (k, (g, &(wr, wi))) in got.iter().zip(&want).enumerate() {
                let w = Complex64::new(wr, wi);
                let ulps = (g - w).norm() / w.norm() / f64::EPSILON;
                assert!(ulps <= 4.0, "phi_{} at {z}: {ulps:.1} ulps", k + 1);
            }
        }
    }

    #[test]
    fn phi_functions_match_their_definitions_on_both_branches() {
        for z in [
            Complex64::new(1e-9, 0.0),
            Complex64::new(-0.3, 1.1),
            Complex64::new(0.99, 0.0),
            Complex64::new(1.01, 0.0),
            Complex64::new(0.0, -0.999),
            Complex64::new(1.9, 0.0),
            Complex64::new(-40.0, 70.0),
            Complex64::new(0.0, 0.0),
        ] {
            let p = phis(z, z.exp());
            // phi_1 by its integral definition int_0^1 e^{z(1-r)} dr, 2000-point Gauss-free
            // Simpson (independent of both branches)
            let m = 20000;
            for (k, pk) in p.iter().enumerate() {
                // phi_k(z) = int_0^1 e^{(1-r) z} r^{k-1} / (k-1)! dr
                let f = |r: f64| (z * (1.0 - r)).exp() * r.powi(k as i32) * inv_fact(k);
                let mut acc = f(0.0) + f(1.0);
                for i in 1..m {
                    let r = i as f64 / m as f64;
                    acc += f(r) * if i % 2 == 1 { 4.0 } else { 2.0 };
                }
                let simpson = acc / (3.0 * m as f64);
                assert!(
                    (pk - simpson).norm() <= 1e-10 * simpson.norm().max(1e-3),
                    "phi_{} at {z}: {pk} vs {simpson}",
                    k + 1
                );
            }
        }
    }
}
