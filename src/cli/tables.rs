//! `jounce roots` and `jounce weighting`: tables printed to standard output.

use jounce::Error;
use jounce::error::clip;
use jounce::model::PiecewiseLinear;
use jounce::model::declared::Declared;
use jounce::model::vehicle::{HarmonicRoad, OnVehicle, Vehicle, VehicleSpec, with_vehicle};

/// The eigenvalues of every mode of a model (its natural frequencies and damping ratios).
pub(crate) fn model_roots(spec: &VehicleSpec, json: bool) -> Result<(), Error> {
    let road = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    let (rows, count) = with_vehicle(spec, road, Roots)?;
    if json {
        let modes: Vec<serde_json::Value> = rows
            .iter()
            .map(|(m, r)| {
                serde_json::json!({
                    "mode": m,
                    "roots": r.iter().map(|&(a, b)| [a, b]).collect::<Vec<_>>(),
                })
            })
            .collect();
        say!(
            "{}",
            serde_json::json!({ "model": spec.name, "modes": modes, "mode_count": count })
        )?;
    } else {
        say!(
            "{:>18} {:>18} {:>12} {:>10}  mode",
            "real [1/s]",
            "imag [rad/s]",
            "f_n [Hz]",
            "zeta"
        )?;
        for (m, r) in &rows {
            for &(re, im) in r {
                let wn = re.hypot(im);
                let zeta = if wn > 0.0 { -re / wn } else { f64::NAN };
                say!(
                    "{re:>18.10} {im:>18.10} {:>12.6} {zeta:>10.6}  {m}",
                    wn / (2.0 * std::f64::consts::PI)
                )?;
            }
        }
        if count > rows.len() {
            say!("({} of {count} modes shown)", rows.len())?;
        }
    }
    Ok(())
}

/// Every mode's eigenvalues, by mode label, sorted by magnitude; and the number of modes.
struct Roots;

/// A mode's label and its eigenvalues as (real, imaginary).
type ModeRoots = (String, Vec<(f64, f64)>);

impl OnVehicle for Roots {
    type Output = (Vec<ModeRoots>, usize);
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> Result<Self::Output, Error> {
        let v = car.description();
        let count = jounce::model::Declare::mode_count(v);
        let mut rows = Vec::new();
        for m in 0..count.min(MAX_ROOT_MODES) {
            let mode = jounce::model::vehicle::VehicleMode(m as u32);
            // Dynamically sized: the Schur form of a generic `SMatrix<N, N>` is not available.
            let a = car.matrix(mode);
            let ev = jounce::nalgebra::DMatrix::from_column_slice(N, N, a.as_slice())
                .try_schur(1e-14, 100_000)
                .map(|s| s.complex_eigenvalues())
                .ok_or(Error::LinearAlgebra {
                    mode: v.mode_label(mode),
                    what: "the eigenvalue iteration did not converge",
                })?;
            let mut roots: Vec<(f64, f64)> = ev.iter().map(|z| (z.re, z.im)).collect();
            roots.sort_by(|p, q| {
                (p.0 * p.0 + p.1 * p.1)
                    .total_cmp(&(q.0 * q.0 + q.1 * q.1))
                    .then(q.1.total_cmp(&p.1))
            });
            rows.push((v.mode_label(mode), roots));
        }
        Ok((rows, count))
    }
}

/// Most modes `roots` lists.
const MAX_ROOT_MODES: usize = 256;

/// Most frequencies `weighting` evaluates.
const MAX_WEIGHTING_FREQS: usize = 10_000;

pub(crate) fn weighting(filter: &str, freqs: Option<&str>, json: bool) -> Result<(), Error> {
    use jounce::analysis::weighting::{Weighting, third_octave_bands};
    let w = Weighting::from_name(filter)?;
    let freqs: Vec<f64> = match freqs {
        None => third_octave_bands().iter().map(|b| b.0).collect(),
        Some(list) => {
            let parts: Vec<&str> = list.split(',').map(str::trim).collect();
            if parts.len() > MAX_WEIGHTING_FREQS {
                return Err(Error::InvalidOption {
                    name: "--freq-hz",
                    value: format!("{} frequencies", parts.len()),
                    why: "at most 10000 frequencies",
                });
            }
            parts
                .iter()
                .map(|p| {
                    p.parse::<f64>()
                        .ok()
                        .filter(|f| f.is_finite() && *f > 0.0 && *f <= 1e6)
                        .ok_or_else(|| Error::InvalidOption {
                            name: "--freq-hz",
                            value: clip(p),
                            why: "each frequency must be a number, finite, > 0 and at most 1e6 Hz",
                        })
                })
                .collect::<Result<_, _>>()?
        }
    };
    if json {
        let rows: Vec<serde_json::Value> = freqs
            .iter()
            .map(|&f| serde_json::json!({ "f_hz": f, "magnitude": w.magnitude(f) }))
            .collect();
        say!(
            "{}",
            serde_json::json!({ "filter": w.name(), "values": rows })
        )?;
    } else {
        say!("{:>12} {:>14} {:>10}", "f [Hz]", "|W|", "dB")?;
        for f in freqs {
            let m = w.magnitude(f);
            say!("{f:>12} {m:>14.6} {:>10.3}", 20.0 * m.log10())?;
        }
    }
    Ok(())
}
