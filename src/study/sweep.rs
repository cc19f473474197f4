//! Steady-state sweeps over frequency or over any model parameter, as a [`SweepPlan`]: a
//! list of independent points whose rows can be computed in any order, on any machine, and
//! written into `sweep.csv` a part at a time.
//!
//! Every row depends only on the plan and its own point (no continuation from a neighbour),
//! so a plan split into [`Shard`]s gives, once the parts are [`merge`]d, the very bytes of the
//! unsharded file; the Python package's Dask path computes the same rows through the same
//! function.

use std::fmt::Write as _;
use std::io::Write;
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::clip;
use crate::integrators::Method;
use crate::io::{create, sweep_stat_meaning};
use crate::model::Declared;
use crate::model::vehicle::{HarmonicRoad, OnVehicle, Vehicle, VehicleSpec, with_vehicle};
use crate::{Error, Result};

use super::shard::io;
use super::steady::{orbit_from_rest_with, orbit_statistics};
use super::{ModelSource, check, check_freq, columns, model_columns};
use crate::exact::EigenCache;

use super::fields::{check_edited, edit_field};
pub use super::fields::{field_unit, index_path, set_field, set_param};
pub use super::shard::{
    MANIFEST_FORMAT, MAX_SHARDS, Manifest, Merged, SHARD_FILE, SWEEP_FILE, Shard, fingerprint,
    merge, read_manifest, seal,
};

/// A sweep: every point it computes and how. A vehicle model over frequency or over one of
/// its parameters; each point is the periodic steady state with its Floquet multipliers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPlan {
    /// The model.
    pub spec: VehicleSpec,
    /// Road amplitude \[m\] (unless `param` is `amplitude`).
    pub amplitude: f64,
    /// `f_hz` (a frequency sweep), `amplitude`, or a path in the model file
    /// (`elements[1].stiffness`).
    pub param: String,
    /// Excitation frequency of a parameter sweep \[Hz\] (`None`: a frequency sweep).
    pub freq_hz: Option<f64>,
    /// The swept values.
    pub values: Vec<f64>,
    /// The integrator of the steady states.
    #[serde(default)]
    pub method: Method,
}

/// Most points of one sweep (some minutes of work at the paper's scan step).
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// `n` linearly spaced frequencies from `f_min` to `f_max`, both included
/// (`2 <= n <=` [`MAX_SWEEP_POINTS`]).
pub fn frequency_grid(f_min: f64, f_max: f64, n: usize) -> Result<Vec<f64>> {
    if !(f_min.is_finite() && f_min > 0.0) {
        return Err(Error::InvalidOption {
            name: "f_min",
            value: format!("{f_min}"),
            why: "must be finite and > 0",
        });
    }
    if !(f_max.is_finite() && f_max > f_min) {
        return Err(Error::InvalidOption {
            name: "f_max",
            value: format!("{f_max}"),
            why: "must be finite and greater than f_min (the range is empty or inverted)",
        });
    }
    if !(2..=MAX_SWEEP_POINTS).contains(&n) {
        return Err(Error::InvalidOption {
            name: "points",
            value: format!("{n}"),
            why: "a sweep needs at least 2 points and at most 100000",
        });
    }
    Ok((0..n)
        .map(|i| {
            if i == n - 1 {
                f_max
            } else {
                f_min + (f_max - f_min) * i as f64 / (n - 1) as f64
            }
        })
        .collect())
}

fn need(name: &'static str, v: Option<f64>) -> Result<f64> {
    v.ok_or(Error::InvalidOption {
        name,
        value: "(missing)".into(),
        why: "required for a frequency sweep (or sweep a model parameter with {param})",
    })
}

/// The checked `--points` of a sweep.
pub fn check_points(points: usize) -> Result<usize> {
    if (2..=MAX_SWEEP_POINTS).contains(&points) {
        Ok(points)
    } else {
        Err(Error::InvalidOption {
            name: "points",
            value: format!("{points}"),
            why: "must be at least 2 and at most 100000",
        })
    }
}

/// `points` frequencies from `f_min` to `f_max`, both included, checked.
pub fn frequency_range(f_min: f64, f_max: f64, points: usize) -> Result<Vec<f64>> {
    check_freq("f_min", f_min)?;
    check_freq("f_max", f_max)?;
    if f_max <= f_min {
        return Err(Error::InvalidOption {
            name: "f_max",
            value: format!("{f_max}"),
            why: "must be greater than {f_min}",
        });
    }
    frequency_grid(f_min, f_max, check_points(points)?)
}

/// What a sweep is asked for, as the command line and the Python package take it.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct SweepRequest {
    /// Lowest frequency of a frequency sweep \[Hz\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "HZ",
            help = "Lowest frequency [Hz]"
        )
    )]
    pub f_min: Option<f64>,
    /// Highest frequency of a frequency sweep \[Hz\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "HZ",
            help = "Highest frequency [Hz]"
        )
    )]
    pub f_max: Option<f64>,
    /// A model parameter to sweep instead of the frequency (`elements[1].stiffness`,
    /// `amplitude`, ...).
    #[cfg_attr(feature = "cli", arg(long, value_name = "PATH", requires_all = ["from", "to", "freq_hz"], help = "A model parameter to sweep instead of the frequency, by its path in the model file: `elements[1].stiffness`, `bodies[0].mass`, `elements[1].slopes[0]`, `gravity`, or `amplitude`"))]
    pub param: Option<String>,
    /// First value of `param`.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "X",
            help = "First value of --param"
        )
    )]
    pub from: Option<f64>,
    /// Last value of `param`.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "Y",
            help = "Last value of --param"
        )
    )]
    pub to: Option<f64>,
    /// Excitation frequency of a parameter sweep \[Hz\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "HZ",
            help = "Excitation frequency of a --param sweep [Hz]"
        )
    )]
    pub freq_hz: Option<f64>,
    /// Road amplitude \[m\] (models other than the paper's car).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "M",
            help = "Road amplitude [m] (models other than the paper's car)"
        )
    )]
    pub amplitude: Option<f64>,
    /// Number of points, both ends included.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "N",
            default_value_t = 100,
            help = "Number of frequencies, both ends included"
        )
    )]
    pub points: usize,
    /// Integrator of the steady states.
    #[cfg_attr(feature = "cli", arg(skip))]
    pub method: Method,
}

/// What a sweep plan sweeps: the road's frequency, its amplitude at a fixed frequency, or a
/// field of the model at a fixed frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Swept {
    Frequency,
    Amplitude { freq_hz: f64 },
    Field { freq_hz: f64 },
}

impl SweepPlan {
    /// The plan of `request` on `model`, every point checked before any work.
    pub fn new(model: &ModelSource, r: &SweepRequest) -> Result<SweepPlan> {
        let spec = model.spec.clone();
        let amplitude = model.amplitude(r.amplitude)?;
        let plan = match &r.param {
            None => SweepPlan {
                spec,
                amplitude,
                param: "f_hz".into(),
                freq_hz: None,
                values: frequency_range(
                    need("f_min", r.f_min)?,
                    need("f_max", r.f_max)?,
                    r.points,
                )?,
                method: r.method,
            },
            Some(p) => {
                let x0 = spec.tracks.first().map_or(0.0, |t| t.x);
                if p == "speed" && spec.tracks.iter().all(|t| t.x == x0) {
                    return Err(Error::InvalidOption {
                        name: "param",
                        value: "speed".into(),
                        why: "under a harmonic road the speed only sets the delays between tracks at different x, and this model's tracks all lie at one x: every row would be the same",
                    });
                }
                let (a, b) = (need("from", r.from)?, need("to", r.to)?);
                for (n, v) in [("from", a), ("to", b)] {
                    check(n, v, -1e300, true, 1e300, "must be finite")?;
                }
                let n = check_points(r.points)?;
                let values = (0..n)
                    .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                    .collect();
                SweepPlan {
                    spec,
                    amplitude,
                    param: p.clone(),
                    freq_hz: Some(check_freq("freq_hz", need("freq_hz", r.freq_hz)?)?),
                    values,
                    method: r.method,
                }
            }
        };
        // Every point's model is checked before any work (errors name the parameter and the
        // value); the model itself was checked when it was loaded, so only an edited one is
        // assembled here.
        for i in 0..plan.len() {
            let (spec, _) = plan.point(i)?;
            if let Swept::Field { .. } = plan.swept() {
                check_edited(&spec, &[(&plan.param, plan.values[i])])?;
            }
        }
        Ok(plan)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether the plan has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The swept values (the first column).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The model and road of point `i` of a generic plan; an edited model is not checked
    /// here (the plan checks every point, a run's assembly checks its own).
    fn point(&self, i: usize) -> Result<(VehicleSpec, HarmonicRoad)> {
        let v = self.values[i];
        let amplitude = self.amplitude;
        Ok(match self.swept() {
            Swept::Frequency => (
                self.spec.clone(),
                HarmonicRoad {
                    amplitude,
                    freq_hz: check_freq("f_min/f_max", v)?,
                },
            ),
            Swept::Amplitude { freq_hz } => {
                check(
                    "from/to",
                    v,
                    0.0,
                    true,
                    super::MAX_AMPLITUDE,
                    "the swept amplitude must be finite, >= 0 and at most 1e6 m",
                )?;
                (
                    self.spec.clone(),
                    HarmonicRoad {
                        amplitude: v,
                        freq_hz,
                    },
                )
            }
            Swept::Field { freq_hz } => (
                edit_field(&self.spec, &self.param, v, "param")?,
                HarmonicRoad { amplitude, freq_hz },
            ),
        })
    }

    /// What the plan sweeps.
    fn swept(&self) -> Swept {
        match self.freq_hz {
            None => Swept::Frequency,
            Some(freq_hz) if self.param == "amplitude" => Swept::Amplitude { freq_hz },
            Some(freq_hz) => Swept::Field { freq_hz },
        }
    }

    /// The column names of `sweep.csv`.
    pub fn columns(&self) -> Result<Vec<String>> {
        let names = model_columns(&self.spec)?.0;
        let mut header = vec![self.param.clone()];
        for n in &names {
            for stat in ["mean", "rms", "amp"] {
                header.push(format!("{stat}_{n}"));
            }
        }
        header.extend(
            [
                "spectral_radius",
                "converged",
                "stable",
                "events_per_period",
                "periods",
            ]
            .map(String::from),
        );
        Ok(header)
    }

    /// What every column of `sweep.csv` means, with its unit ([`SweepPlan::columns`]'s
    /// order), for the folder's `columns.csv`.
    pub fn column_docs(&self) -> Result<crate::io::ColumnDocs> {
        let SweepPlan { spec, param, .. } = self;
        let (qs, units) = model_columns(spec)?;
        let mut d = crate::io::ColumnDocs::new();
        if param == "f_hz" {
            d.add(SWEEP_FILE, param, "Hz", "excitation frequency");
        } else {
            let m = format!("the swept model field {param}");
            d.add(SWEEP_FILE, param, field_unit(param), &m);
        }
        for (q, u) in qs.iter().zip(&units) {
            for stat in ["mean", "rms", "amp"] {
                let n = format!("{stat}_{q}");
                d.add(
                    SWEEP_FILE,
                    &n,
                    u,
                    &sweep_stat_meaning(&n).unwrap_or_default(),
                );
            }
        }
        d.add(
            SWEEP_FILE,
            "spectral_radius",
            "-",
            "largest Floquet multiplier magnitude (stable below 1)",
        );
        d.add(
            SWEEP_FILE,
            "converged",
            "-",
            "1 when a periodic orbit was found; 0 when the search ended without one (the response may not repeat with the input's period): the statistics and the spectral radius are then NaN",
        );
        d.add(
            SWEEP_FILE,
            "stable",
            "-",
            "1 when the orbit is stable (spectral radius below 1), else 0 (also when not converged): an unstable orbit is not the response the car settles to",
        );
        d.add(
            SWEEP_FILE,
            "events_per_period",
            "-",
            "events in one period (0 when not converged)",
        );
        d.add(
            SWEEP_FILE,
            "periods",
            "-",
            "periods integrated in the search for the orbit",
        );
        Ok(d)
    }

    /// The rows of points `range` (in order), computed in parallel; `progress` is called once
    /// per point done.
    pub fn rows(&self, range: Range<usize>, progress: &(dyn Fn() + Sync)) -> Result<Vec<Vec<f64>>> {
        if range.start > range.end || range.end > self.len() {
            return Err(Error::InvalidOption {
                name: "range",
                value: format!("{}..{}", range.start, range.end),
                why: "must lie inside the plan's points",
            });
        }
        let SweepPlan { values, method, .. } = self;
        // The points share their modes' eigendecompositions (a frequency sweep keeps
        // every matrix; the rows are bit for bit those without sharing).
        let eigen = Arc::new(EigenCache::new());
        range
            .into_par_iter()
            .map(|i| -> Result<Vec<f64>> {
                // Which point failed (a cancelled run is no point's failure).
                let at = |e: Error| match e {
                    Error::Cancelled => e,
                    e => Error::AtPoint {
                        point: format!(
                            "{} = {} (point {} of {})",
                            self.param,
                            values[i],
                            i + 1,
                            self.len()
                        ),
                        source: Box::new(e),
                    },
                };
                let (spec, road) = self.point(i).map_err(at)?;
                let period = 1.0 / road.freq_hz;
                let mut row = vec![values[i]];
                let job = SweepRow {
                    period,
                    eigen: &eigen,
                    method: *method,
                    row: &mut row,
                };
                with_vehicle(&spec, road, job).map_err(at)?;
                progress();
                Ok(row)
            })
            .collect()
    }

    /// Append one row of `sweep.csv` (its line, newline included) to `line`: the shortest
    /// round-trip floats; the two flags and the two counts (the last four columns) as
    /// integers.
    pub fn format_row(&self, row: &[f64], line: &mut String) {
        let mut fmt = ryu::Buffer::new();
        let ints = 4;
        let n = row.len();
        for (k, &v) in row.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            if k + ints >= n {
                let _ = write!(line, "{}", v as u64);
            } else {
                line.push_str(fmt.format(v));
            }
        }
        line.push('\n');
    }

    /// How many of `rows` are unstable orbits (`converged` 1, `stable` 0).
    pub fn unstable(&self, rows: &[Vec<f64>]) -> usize {
        // `converged` and `stable` are the fourth and third columns from the end.
        rows.iter()
            .filter(|r| r.len() >= 4 && r[r.len() - 4] == 1.0 && r[r.len() - 3] == 0.0)
            .count()
    }

    /// The swept values of the `rows` whose orbit search found no periodic orbit
    /// (`converged` 0).
    pub fn not_converged(&self, rows: &[Vec<f64>]) -> Vec<f64> {
        rows.iter()
            .filter(|r| r.len() >= 4 && r[r.len() - 4] == 0.0)
            .map(|r| r[0])
            .collect()
    }

    /// Write `rows` into the folder `dir`: `sweep.csv` ([`write_csv`](Self::write_csv)) and
    /// `columns.csv` ([`column_docs`](Self::column_docs)).
    pub fn write_folder(&self, dir: &Path, rows: &[Vec<f64>]) -> Result<()> {
        self.write_csv(&dir.join(SWEEP_FILE), rows)?;
        self.column_docs()?.write(dir)
    }

    /// Write `sweep.csv` (header and `rows`) to `path`, synced.
    pub fn write_csv(&self, path: &Path, rows: &[Vec<f64>]) -> Result<()> {
        let mut text = self.columns()?.join(",");
        text.push('\n');
        let mut f = create(path)?;
        for r in rows {
            self.format_row(r, &mut text);
            if text.len() > 1 << 16 {
                f.write_all(text.as_bytes()).map_err(io(path))?;
                text.clear();
            }
        }
        f.write_all(text.as_bytes()).map_err(io(path))?;
        f.flush().map_err(io(path))?;
        f.get_ref().sync_all().map_err(io(path))
    }

    /// A fingerprint of the plan (FNV-1a, 64 bits, of its JSON and the crate version): parts
    /// of one study carry the same one.
    pub fn fingerprint(&self) -> Result<String> {
        let json = serde_json::to_string(self).map_err(|e| Error::InvalidModel {
            field: "plan".into(),
            why: e.to_string(),
        })?;
        Ok(fingerprint(&json))
    }

    /// The plan as JSON (what [`SweepPlan::from_json`] reads back; what Dask tasks carry).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string(self).map_err(|e| Error::InvalidModel {
            field: "plan".into(),
            why: e.to_string(),
        })
    }

    /// A plan from its JSON, checked (its model, its point count). Each point is checked
    /// again when its row is computed (`rows` builds it), so a task that computes a few rows
    /// does not check every point of the plan.
    pub fn from_json(text: &str) -> Result<SweepPlan> {
        let plan: SweepPlan = serde_json::from_str(text).map_err(|e| Error::InvalidModel {
            field: "plan".into(),
            why: clip(&e.to_string()),
        })?;
        crate::model::vehicle::file::check(&plan.spec)?;
        check_points(plan.values.len())?;
        Ok(plan)
    }
}

/// The steady state of one sweep point, appended to its row (which holds the swept value).
struct SweepRow<'a> {
    period: f64,
    eigen: &'a Arc<EigenCache>,
    method: Method,
    row: &'a mut Vec<f64>,
}

impl OnVehicle for SweepRow<'_> {
    type Output = ();
    fn run<const N: usize, const W: usize>(self, car: Declared<Vehicle<N>, N>) -> Result<()> {
        let SweepRow {
            period,
            eigen,
            method,
            row,
        } = self;
        match orbit_from_rest_with(&car, period, Some(eigen), method) {
            Ok(orbit) => {
                for s in &orbit_statistics(&car, &orbit.solution, period)? {
                    row.extend_from_slice(&s[..3]);
                }
                let radius = super::steady::vehicle_radius(car.description(), &orbit);
                row.push(radius);
                row.push(1.0);
                row.push(f64::from(u8::from(radius < 1.0)));
                row.push(orbit.solution.events.len() as f64);
                row.push(orbit.periods as f64);
            }
            // No periodic orbit found within the search's budget: the row says so
            // (statistics and radius NaN, `converged` 0) and the sweep goes on.
            Err(Error::SteadyStateNotConverged { periods, .. }) => {
                let n = columns(&car).0.len();
                row.extend(std::iter::repeat_n(f64::NAN, 3 * n + 1));
                row.extend([0.0, 0.0, 0.0, periods as f64]);
            }
            Err(e) => return Err(e),
        }
        Ok(())
    }
}

/// Compute part `shard` of `plan` and write it into `dir` as `sweep.csv` (with the full
/// header) and `shard.json`; returns the manifest and the part's rows.
pub fn write_part(
    plan: &SweepPlan,
    shard: Shard,
    dir: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<(Manifest, Vec<Vec<f64>>)> {
    shard.check(plan.len())?;
    let range = shard.range(plan.len());
    let rows = plan.rows(range.clone(), progress)?;
    let unstable = plan.unstable(&rows);
    let not_converged = plan.not_converged(&rows).len();
    plan.write_folder(dir, &rows)?;
    let m = seal(
        dir,
        Manifest {
            format: MANIFEST_FORMAT.into(),
            file: SWEEP_FILE.into(),
            jounce: env!("CARGO_PKG_VERSION").into(),
            plan: plan.fingerprint()?,
            shard,
            points: plan.len(),
            first: range.start,
            rows: rows.len(),
            crc32: String::new(),
            unstable,
            not_converged,
        },
    )?;
    Ok((m, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plan carried as JSON (to Python, to Dask workers) holds the very values of the plan
    /// it came from: the rows a task computes are the rows the CLI computes.
    #[test]
    fn a_plan_through_json_keeps_every_value_bit_for_bit() {
        let spec = crate::model::vehicle::presets::quarter_car_stops();
        let model = ModelSource::from(spec);
        let paper = ModelSource::preset("paper").unwrap();
        let mut checked = 0;
        for (f_min, f_max, points) in [(0.5, 20.0, 80), (0.3, 17.7, 997), (1.1, 3.3, 61)] {
            for m in [&model, &paper] {
                let plan = SweepPlan::new(
                    m,
                    &SweepRequest {
                        f_min: Some(f_min),
                        f_max: Some(f_max),
                        amplitude: m.default_amplitude.is_none().then_some(0.02),
                        points,
                        ..Default::default()
                    },
                )
                .unwrap();
                let back = SweepPlan::from_json(&plan.to_json().unwrap()).unwrap();
                let bits =
                    |p: &SweepPlan| -> Vec<u64> { p.values.iter().map(|x| x.to_bits()).collect() };
                assert_eq!(bits(&plan), bits(&back), "{f_min}..{f_max} ({points})");
                assert_eq!(plan, back);
                checked += points;
            }
        }
        assert_eq!(checked, 2 * (80 + 997 + 61));
    }
}
