//! Eigendecompositions of a mode's matrix (balanced, in the model's coordinates where it has
//! them, with the Schur form as the fallback for the eigenvalues), the matrix exponential of
//! a mode, and the [`EigenCache`] that shares decompositions between the points of a sweep.

use super::*;

/// Iteration cap of the Schur fallback (a few dozen sweeps per eigenvalue suffice when it
/// converges at all).
const SCHUR_MAX_ITERATIONS: usize = 10_000;

/// Eigendecompositions of flow matrices shared between integrators: the points of a frequency
/// sweep keep their modes' matrices while the forcing changes, so each matrix is decomposed
/// once for the whole sweep instead of once per point. A decomposition taken from the cache
/// is the one a fresh computation gives (the same computation on the same matrix, bit for
/// bit). At most [`EigenCache::CAPACITY`] matrices are kept; beyond them, matrices are
/// decomposed without being stored (memory stays bounded). Safe to share between threads.
#[derive(Debug, Default)]
pub struct EigenCache {
    entries: std::sync::Mutex<Vec<(Vec<u64>, HeldEigen)>>,
}

/// A held decomposition (an `Eigen<N>` of the key's `N`), keyed by the matrix's bits.
type HeldEigen = Arc<dyn std::any::Any + Send + Sync>;

impl EigenCache {
    /// Most matrices kept.
    pub const CAPACITY: usize = 1024;

    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Matrices held.
    pub fn len(&self) -> usize {
        self.entries.lock().map_or(0, |e| e.len())
    }

    /// Whether no matrix is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The decomposition of `a`, computed by `make` unless it is held (a failure is not kept).
    pub(super) fn get_or_insert<const N: usize>(
        &self,
        a: &SMatrix<f64, N, N>,
        coords: Option<&Coordinates<N>>,
        make: impl FnOnce() -> Result<Eigen<N>>,
    ) -> Result<Arc<Eigen<N>>> {
        let mut key: Vec<u64> = a.iter().map(|v| v.to_bits()).collect();
        if let Some(c) = coords {
            key.extend(
                [c.t, c.t_inv, c.matrix]
                    .iter()
                    .flat_map(|m| m.iter().map(|v| v.to_bits())),
            );
        }
        let held = self.entries.lock().ok().and_then(|e| {
            e.iter()
                .find(|(k, _)| *k == key)
                .and_then(|(_, v)| v.clone().downcast::<Eigen<N>>().ok())
        });
        if let Some(e) = held {
            return Ok(e);
        }
        let e = Arc::new(make()?);
        if let Ok(mut entries) = self.entries.lock()
            && entries.len() < Self::CAPACITY
            && !entries.iter().any(|(k, _)| *k == key)
        {
            entries.push((key, e.clone()));
        }
        Ok(e)
    }
}

/// `exp(A h)` of a mode's matrix: [`expm`] of `A h`, or with coordinates `x = T y` of the
/// matrix `A' = T^-1 A T` the model assembled in them, `T exp(A' h) T^-1`.
pub(super) fn expm_mode<const N: usize>(
    a: &SMatrix<f64, N, N>,
    coords: Option<&Coordinates<N>>,
    h: f64,
) -> SMatrix<f64, N, N> {
    let m = coords.map_or(a, |c| &c.matrix);
    let e = expm(&DMatrix::from_fn(N, N, |i, j| m[(i, j)] * h));
    let e = SMatrix::<f64, N, N>::from_fn(|i, j| e[(i, j)]);
    match coords {
        Some(c) => c.t * e * c.t_inv,
        None => e,
    }
}

/// The modal form in the model's coordinates `x = T y`
/// ([`PiecewiseLinear::coordinates`](crate::model::PiecewiseLinear::coordinates)): the
/// eigenvectors `V_y = D W` and their inverse there. The certified scan keeps its points in
/// these coordinates, so that a stiff element's extension, a coordinate of its own, is not
/// formed again as a difference of two large displacements (rounded to `eps` of them) at
/// every mode switch.
#[derive(Debug, Clone)]
pub(crate) struct ModalY<const N: usize> {
    pub(crate) t: SMatrix<f64, N, N>,
    pub(crate) t_inv: SMatrix<f64, N, N>,
    pub(crate) v: SMatrix<Complex64, N, N>,
    pub(crate) vinv: SMatrix<Complex64, N, N>,
}

/// What [`ModeSolution::new`] takes from a matrix's eigendecomposition.
#[derive(Debug)]
pub(super) struct Eigen<const N: usize> {
    /// The eigenvalues (from the Schur form when the decomposition failed).
    pub(super) eigenvalues: Vec<Complex64>,
    /// Eigenvalues, eigenvectors and their inverse, when the decomposition succeeded and the
    /// eigenvector matrix is invertible.
    pub(super) modal: Option<(
        SVector<Complex64, N>,
        SMatrix<Complex64, N, N>,
        SMatrix<Complex64, N, N>,
    )>,
    /// With the model's coordinates `x = T y`: the eigenvectors in them, `D W`, their
    /// inverse `W^-1 D^-1`, and `T`, `T^-1` (see [`ModalY`]).
    pub(super) modal_y: Option<ModalY<N>>,
    /// Condition number of the eigenvector matrix (infinite without one).
    pub(super) condition: f64,
}

impl<const N: usize> Eigen<N> {
    pub(super) fn of(
        a: &SMatrix<f64, N, N>,
        coords: Option<&Coordinates<N>>,
        label: &str,
    ) -> Result<Self> {
        // Decompose the balanced matrix B = D^-1 A D: a stiff mode's matrix has entries of
        // very different sizes (k/m beside 1), and an unbalanced decomposition's backward
        // error, eps |A|, swamps the slow eigenvalues. D holds powers of two, so V = D W
        // (W the eigenvectors of B) and V^-1 = W^-1 D^-1 carry no rounding of their own.
        // With the model's coordinates x = T y, A is replaced by the matrix assembled in
        // them, A' = T^-1 A T, which holds the soft rates the rounded A lost beside the stiff
        // ones: V = T D W and V^-1 = W^-1 D^-1 T^-1.
        let (b, d) = balance(coords.map_or(a, |c| &c.matrix));
        let fa = faer::Mat::<f64>::from_fn(N, N, |i, j| b[(i, j)]);
        let eig = fa.eigen().ok();
        let mut eigenvalues = Vec::new();
        let mut modal = None;
        let mut modal_y = None;
        let mut condition = f64::INFINITY;
        if let Some(eig) = &eig {
            let s = eig.S().column_vector();
            let u = eig.U();
            let lambda = SVector::<Complex64, N>::from_fn(|i, _| s[i]);
            eigenvalues = lambda.iter().copied().collect();
            let w = SMatrix::<Complex64, N, N>::from_fn(|i, j| u[(i, j)]);
            if let Some(winv) = w.try_inverse() {
                let mut v = SMatrix::<Complex64, N, N>::from_fn(|i, j| w[(i, j)] * d[i]);
                let mut vinv = SMatrix::<Complex64, N, N>::from_fn(|i, j| winv[(i, j)] / d[j]);
                if let Some(c) = coords {
                    modal_y = Some(ModalY {
                        t: c.t,
                        t_inv: c.t_inv,
                        v,
                        vinv,
                    });
                    v = c.t.map(|x| Complex64::new(x, 0.0)) * v;
                    vinv *= c.t_inv.map(|x| Complex64::new(x, 0.0));
                }
                // The condition of V itself, not of W: the modal sum is formed in the
                // state's own coordinates, where nearly repeated eigenvalues make nearly
                // parallel columns whatever the balancing did for the decomposition.
                condition = v.norm() * vinv.norm();
                modal = Some((lambda, v, vinv));
            }
        }
        if eigenvalues.is_empty() {
            // Fall back to the characteristic roots from nalgebra's Schur form, with an
            // iteration cap: its unbounded variant (`complex_eigenvalues`) can loop for ever.
            let ad = DMatrix::<f64>::from_fn(N, N, |i, j| a[(i, j)]);
            let schur = ad
                .try_schur(f64::EPSILON, SCHUR_MAX_ITERATIONS)
                .ok_or_else(|| Error::LinearAlgebra {
                    mode: label.into(),
                    what: "no eigenvalues: both the eigendecomposition and the Schur iteration failed",
                })?;
            eigenvalues = schur.complex_eigenvalues().iter().copied().collect();
        }
        Ok(Eigen {
            eigenvalues,
            modal,
            modal_y,
            condition,
        })
    }
}
