//! Modes of vibration of a vehicle: for each regime asked for (by default those it can take
//! at rest), the eigenvalues of its flow matrix with their frequencies and damping ratios,
//! and each mode's shape over the degrees of freedom, labelled by the one that holds most of
//! the mode's kinetic energy (heave, pitch and roll of the heaviest body, hop of the others).
//!
//! Conventions: a complex pair `lambda = -zeta omega_n +- i omega_n sqrt(1 - zeta^2)` is one
//! oscillatory mode with undamped natural frequency `|lambda| / 2 pi`, damped frequency
//! `Im lambda / 2 pi` and damping ratio `-Re lambda / |lambda|`; a real eigenvalue is an
//! overdamped mode (time constant `-1 / lambda`); an eigenvalue below [`RIGID_FRACTION`] of
//! the largest is a rigid-body mode (a free body: a wheel in the air). The shape is the
//! displacement part `phi` of the eigenvector divided by its entry on the dominant degree of
//! freedom (amplitude 1, phase 0 there); `energy` is each degree of freedom's share
//! `m_i |phi_i|^2 / sum m_j |phi_j|^2` (the mass matrix is diagonal).

use crate::error::{Error, Result, clip};
use crate::exact::matrix::balance;
use crate::model::vehicle::{Vehicle, VehicleMode};
use crate::model::{Declared, PiecewiseLinear};
use nalgebra::{Complex, SMatrix};

/// Most regimes one call analyses; a larger selection lists the first ones and says how many
/// there were.
pub const MAX_REGIMES: usize = 256;

/// An eigenvalue whose modulus is below this fraction of the largest one's is a rigid-body
/// mode (in exact arithmetic zero; rounding leaves about `eps` of the largest).
pub const RIGID_FRACTION: f64 = 1e-8;

/// A share of the kinetic energy at or above this makes a second degree of freedom part of a
/// mode's label (`heave + pitch`).
pub const COUPLED_SHARE: f64 = 0.3;

/// What kind of mode an eigenvalue (or a complex pair) is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// A complex pair: a damped oscillation.
    Oscillatory,
    /// A real negative eigenvalue: an exponential decay.
    Overdamped,
    /// A zero eigenvalue: a free rigid-body motion.
    Rigid,
    /// A real positive eigenvalue: the regime is unstable.
    Unstable,
    /// The relative motion a sticking friction element holds (a double zero eigenvalue of
    /// the constrained flow, one per sticking element): no vibration while it sticks.
    Stuck,
}

impl ModeKind {
    /// The name used in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            ModeKind::Oscillatory => "oscillatory",
            ModeKind::Overdamped => "overdamped",
            ModeKind::Rigid => "rigid",
            ModeKind::Unstable => "unstable",
            ModeKind::Stuck => "stuck",
        }
    }
}

/// One degree of freedom's part in a mode shape.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DofShare {
    /// The degree of freedom (`body.z`, `body.pitch`, `front_wheel.z`).
    pub dof: String,
    /// Its unit (`m` or `rad`); the amplitude is in this unit per unit of the dominant one.
    pub unit: &'static str,
    /// `|phi_i / phi_k|`, `k` the dominant degree of freedom.
    pub amplitude: f64,
    /// `arg(phi_i / phi_k)` \[deg\]; NaN where the amplitude is at most
    /// [`PHASE_FLOOR`](super::PHASE_FLOOR), a part that is rounding (the roll in the heave
    /// mode of a symmetric car), whose phase rounding sets (`null` in JSON).
    pub phase_deg: f64,
    /// Share of the mode's kinetic energy, `m_i |phi_i|^2 / sum m_j |phi_j|^2`.
    pub energy: f64,
}

/// One mode of vibration of a regime.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VibrationMode {
    /// Oscillatory, overdamped, rigid or unstable.
    pub kind: ModeKind,
    /// The eigenvalue `(Re, Im)` \[1/s, rad/s\] (of a pair, the one with `Im > 0`).
    pub eigenvalue: (f64, f64),
    /// Damped natural frequency `Im lambda / 2 pi` \[Hz\] (0 for a real eigenvalue).
    pub damped_hz: f64,
    /// Undamped natural frequency `|lambda| / 2 pi` \[Hz\] of an oscillatory mode; of a real
    /// eigenvalue, the corner frequency of its decay (the same formula; an overdamped pair's
    /// undamped frequency is the geometric mean of its two); 0 for a rigid-body mode.
    pub undamped_hz: f64,
    /// Damping ratio `-Re lambda / |lambda|` of an oscillatory mode; `None` otherwise.
    pub damping_ratio: Option<f64>,
    /// The degrees of freedom that hold most of its kinetic energy, by name (`heave`,
    /// `pitch`, `front_wheel hop`, `heave + pitch`).
    pub label: String,
    /// The shape, one entry per degree of freedom in order.
    pub shape: Vec<DofShare>,
}

/// The modes of one regime.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RegimeModes {
    /// The regime (`element=regime` for every element with more than one, or `linear`).
    pub regime: String,
    /// Whether it is the regime at rest.
    pub nominal: bool,
    /// Its modes, rigid first, then by undamped natural frequency.
    pub modes: Vec<VibrationMode>,
}

/// Which regimes [`vehicle_modes`] analyses.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Regimes {
    /// Every regime the vehicle can take at rest (a damper at zero velocity on a breakpoint
    /// at zero is in either neighbouring regime), the one it is in first.
    #[default]
    AtRest,
    /// The regime at rest only.
    Nominal,
    /// Every combination of the elements' regimes.
    All,
    /// The regime at rest with these elements (by name) in these regimes (by name).
    Given(Vec<(String, String)>),
}

impl Regimes {
    /// `rest`, `nominal`, `all` or `NAME=REGIME,...`; errors name the option `--regime`.
    pub fn parse(text: &str) -> Result<Self> {
        match text.trim() {
            "rest" => Ok(Regimes::AtRest),
            "nominal" => Ok(Regimes::Nominal),
            "all" => Ok(Regimes::All),
            list => {
                let mut out = Vec::new();
                for part in list.split(',').map(str::trim) {
                    let Some((name, regime)) = part.split_once('=') else {
                        return Err(Error::InvalidOption {
                            name: "regime",
                            value: clip(text),
                            why: "expected rest, nominal, all or ELEMENT=REGIME[,ELEMENT=REGIME...]",
                        });
                    };
                    out.push((name.trim().to_string(), regime.trim().to_string()));
                }
                Ok(Regimes::Given(out))
            }
        }
    }
}

/// The regime of every element (indices into [`Vehicle::regime_names`]): the regime at rest
/// with the elements of `list` (by name) in the regimes named there. Errors name the option
/// `regime` and list the element's regimes.
pub fn given_regimes<const N: usize>(
    v: &Vehicle<N>,
    list: &[(String, String)],
) -> Result<Vec<usize>> {
    let mut regimes = v.regimes(v.mode_at_rest());
    let names = v.element_names();
    for (name, regime) in list {
        let Some(e) = names.iter().position(|n| n == name) else {
            return Err(Error::InvalidOption {
                name: "regime",
                value: clip(name),
                why: "no element of the model has this name (see `jounce preset NAME` for a model's elements)",
            });
        };
        let known = v.regime_names(e);
        let Some(r) = known.iter().position(|n| n == regime) else {
            return Err(Error::InvalidOption {
                name: "regime",
                value: format!(
                    "{}={} (the regimes of `{}`: {})",
                    clip(name),
                    clip(regime),
                    clip(name),
                    if known.len() > 1 {
                        known.join(", ")
                    } else {
                        "none, it has one law".into()
                    }
                ),
                why: "the element has no such regime",
            });
        };
        regimes[e] = r;
    }
    Ok(regimes)
}

/// The modes of `car` in the regimes `which` selects, and how many regimes the selection
/// holds (at most [`MAX_REGIMES`] are analysed).
pub fn vehicle_modes<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    which: &Regimes,
) -> Result<(Vec<RegimeModes>, usize)> {
    let v = car.description();
    let nominal = v.regimes(v.mode_at_rest());
    let choices: Vec<Vec<usize>> = match which {
        Regimes::AtRest => v.regimes_at_rest(),
        Regimes::Nominal => nominal.iter().map(|&r| vec![r]).collect(),
        Regimes::All => (0..nominal.len())
            .map(|e| {
                let mut all: Vec<usize> = (0..v.regime_names(e).len().max(1)).collect();
                all.retain(|&r| r != nominal[e]);
                all.insert(0, nominal[e]);
                all
            })
            .collect(),
        Regimes::Given(list) => given_regimes(v, list)?
            .into_iter()
            .map(|r| vec![r])
            .collect(),
    };
    let total = choices
        .iter()
        .map(|c| c.len())
        .try_fold(1usize, |acc, n| acc.checked_mul(n))
        .unwrap_or(usize::MAX);
    let rest = v.mode_at_rest();
    let mut out = Vec::new();
    let mut pick = vec![0usize; choices.len()];
    for _ in 0..total.min(MAX_REGIMES) {
        let regimes: Vec<usize> = pick.iter().zip(&choices).map(|(&i, c)| c[i]).collect();
        let mode = v.mode_of(&regimes).ok_or_else(|| Error::InvalidOption {
            name: "regime",
            value: format!("{regimes:?}"),
            why: "not a regime of every element",
        })?;
        out.push(regime_modes(car, mode, mode == rest)?);
        // The next combination (mixed radix, the first element fastest).
        for (i, c) in pick.iter_mut().zip(&choices) {
            *i += 1;
            if *i < c.len() {
                break;
            }
            *i = 0;
        }
    }
    Ok((out, total))
}

/// The modes of `car` in `mode`.
fn regime_modes<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    mode: VehicleMode,
    nominal: bool,
) -> Result<RegimeModes> {
    let v = car.description();
    let label = v.mode_label(mode);
    let a: SMatrix<f64, N, N> = car.matrix(mode);
    if a.iter().any(|x| !x.is_finite()) {
        return Err(Error::LinearAlgebra {
            mode: label,
            what: "the flow matrix has a non-finite entry",
        });
    }
    // Balanced first (a diagonal similarity of powers of two), as the exact integrator does:
    // the eigenvectors are then `D W`.
    let (b, d) = balance(&a);
    let eig = faer::Mat::<f64>::from_fn(N, N, |i, j| b[(i, j)])
        .eigen()
        .map_err(|_| Error::LinearAlgebra {
            mode: label.clone(),
            what: "the eigendecomposition did not converge",
        })?;
    let s = eig.S().column_vector();
    let u = eig.U();
    let n = N / 2;
    let lambdas: Vec<Complex<f64>> = (0..N).map(|k| s[k]).collect();
    let scale = lambdas.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let masses = v.masses();
    let dofs = v.dof_names();
    let units = v.state_units();
    let main = main_body(dofs, masses);
    let mut modes = Vec::new();
    // A sticking friction element holds its relative motion: the constrained flow has a
    // double zero eigenvalue for it (a defective one, which rounding scatters to about
    // sqrt(eps) of the matrix), the smallest ones in modulus.
    let held = 2 * v.sticking(mode).len();
    let mut by_size: Vec<usize> = (0..N).collect();
    by_size.sort_by(|&i, &j| lambdas[i].norm().total_cmp(&lambdas[j].norm()));
    let stuck: Vec<usize> = by_size[..held.min(N)].to_vec();
    let mut rigid_seen = 0;
    for (k, &l) in lambdas.iter().enumerate() {
        if let Some(pos) = stuck.iter().position(|&i| i == k) {
            if pos % 2 == 0 {
                let phi: Vec<Complex<f64>> = (0..n).map(|i| u[(i, k)] * d[i]).collect();
                let shape = mode_shape(&phi, masses, dofs, units);
                let zero = Complex::new(0.0, 0.0);
                modes.push(vibration_mode(
                    ModeKind::Stuck,
                    zero,
                    mode_label(&shape, &main),
                    shape,
                ));
            }
            continue;
        }
        let w = l.norm();
        let real = l.im.abs() <= 1e-12 * w;
        let rigid = w <= RIGID_FRACTION * scale || scale == 0.0;
        if rigid {
            // A free degree of freedom has a double zero eigenvalue (rounded to a pair of
            // tiny real or complex ones): one rigid-body mode per two.
            rigid_seen += 1;
            if rigid_seen % 2 == 0 {
                continue;
            }
        } else if !real && l.im < 0.0 {
            continue; // the conjugate of a pair listed with its partner
        }
        let phi: Vec<Complex<f64>> = (0..n).map(|i| u[(i, k)] * d[i]).collect();
        let shape = mode_shape(&phi, masses, dofs, units);
        let kind = if rigid {
            ModeKind::Rigid
        } else if !real {
            ModeKind::Oscillatory
        } else if l.re < 0.0 {
            ModeKind::Overdamped
        } else {
            ModeKind::Unstable
        };
        modes.push(vibration_mode(kind, l, mode_label(&shape, &main), shape));
    }
    let zero = |k: ModeKind| !matches!(k, ModeKind::Rigid | ModeKind::Stuck);
    modes.sort_by(|p, q| {
        zero(p.kind)
            .cmp(&zero(q.kind))
            .then(p.undamped_hz.total_cmp(&q.undamped_hz))
    });
    Ok(RegimeModes {
        regime: label,
        nominal,
        modes,
    })
}

/// The shape of a mode whose displacement part is `phi`: each degree of freedom's amplitude
/// and phase relative to the one holding most of the kinetic energy, and its energy share.
fn mode_shape(
    phi: &[Complex<f64>],
    masses: &[f64],
    dofs: &[String],
    units: &[&'static str],
) -> Vec<DofShare> {
    let n = phi.len();
    let energy: Vec<f64> = (0..n).map(|i| masses[i] * phi[i].norm_sqr()).collect();
    let total: f64 = energy.iter().sum();
    let dominant = (0..n)
        .max_by(|&i, &j| energy[i].total_cmp(&energy[j]))
        .unwrap_or(0);
    let reference = phi[dominant];
    (0..n)
        .map(|i| {
            let r = if reference.norm() > 0.0 {
                phi[i] / reference
            } else {
                Complex::new(0.0, 0.0)
            };
            let amplitude = r.norm();
            DofShare {
                dof: dofs[i].clone(),
                unit: units[i],
                amplitude,
                phase_deg: if super::phase_resolved(amplitude, 1.0) {
                    r.im.atan2(r.re).to_degrees()
                } else {
                    f64::NAN
                },
                energy: if total > 0.0 { energy[i] / total } else { 0.0 },
            }
        })
        .collect()
}

/// The mode of eigenvalue `l`, of `kind`, with its `label` and `shape`: its frequencies and
/// damping ratio.
fn vibration_mode(
    kind: ModeKind,
    l: Complex<f64>,
    label: String,
    shape: Vec<DofShare>,
) -> VibrationMode {
    let w = l.norm();
    let real = l.im.abs() <= 1e-12 * w;
    let two_pi = 2.0 * std::f64::consts::PI;
    VibrationMode {
        kind,
        eigenvalue: (l.re, if real { 0.0 } else { l.im.abs() }),
        damped_hz: if kind == ModeKind::Oscillatory {
            l.im / two_pi
        } else {
            0.0
        },
        undamped_hz: if matches!(kind, ModeKind::Rigid | ModeKind::Stuck) {
            0.0
        } else {
            w / two_pi
        },
        damping_ratio: (kind == ModeKind::Oscillatory).then(|| -l.re / w),
        label,
        shape,
    }
}

/// The body whose vertical degree of freedom is the heaviest (its motions are heave, pitch
/// and roll).
fn main_body(dofs: &[String], masses: &[f64]) -> String {
    let mut best = (f64::NEG_INFINITY, String::new());
    for (name, &m) in dofs.iter().zip(masses) {
        if let Some(body) = name.strip_suffix(".z")
            && m > best.0
        {
            best = (m, body.to_string());
        }
    }
    best.1
}

/// A degree of freedom by its motion: heave, pitch and roll of the main body, `<body> hop`
/// for the vertical motion of another, `<body> <motion>` otherwise.
fn motion(dof: &str, main: &str) -> String {
    let (body, what) = dof.rsplit_once('.').unwrap_or((dof, ""));
    match (body == main, what) {
        (true, "z") => "heave".into(),
        (true, "pitch") => "pitch".into(),
        (true, "roll") => "roll".into(),
        (false, "z") => format!("{body} hop"),
        _ => format!("{body} {what}"),
    }
}

/// The label of a mode: its dominant degree of freedom's motion, and a second one's where it
/// holds at least [`COUPLED_SHARE`] of the energy.
fn mode_label(shape: &[DofShare], main: &str) -> String {
    let mut order: Vec<&DofShare> = shape.iter().collect();
    order.sort_by(|a, b| b.energy.total_cmp(&a.energy));
    match order.as_slice() {
        [] => String::new(),
        [first, second, ..] if second.energy >= COUPLED_SHARE => {
            format!(
                "{} + {}",
                motion(&first.dof, main),
                motion(&second.dof, main)
            )
        }
        [first, ..] => motion(&first.dof, main),
    }
}
