//! Steady-state sweeps over frequency or over any model parameter, as a [`SweepPlan`]: a
//! list of independent points whose rows can be computed in any order, on any machine, and
//! written into `sweep.csv` a part at a time.
//!
//! Every row depends only on the plan and its own point (no continuation from a neighbour),
//! so a plan split into [`Shard`]s gives, once the parts are [`merge`]d, the very bytes of the
//! unsharded file; the Python package's Dask path computes the same rows through the same
//! function.

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Read, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::clip;
use crate::integrators::Method;
use crate::io::{create, sweep_stat_meaning};
use crate::model::vehicle::{HarmonicRoad, VehicleSpec};
use crate::{Error, Result};

use super::steady::{orbit_from_rest_with, orbit_statistics};
use super::{Model, check, check_freq, columns};
use crate::exact::EigenCache;

/// The file a sweep (or each of its parts) writes.
pub const SWEEP_FILE: &str = "sweep.csv";
/// The manifest beside a part's `sweep.csv`.
pub const SHARD_FILE: &str = "shard.json";
/// Most parts a sweep is split into.
pub const MAX_SHARDS: usize = 100_000;
/// Longest line accepted in a part's `sweep.csv` \[bytes\].
const MAX_LINE: u64 = 1 << 20;
/// Largest manifest read \[bytes\].
const MAX_MANIFEST: u64 = 1 << 16;
/// What a manifest says it is.
pub const MANIFEST_FORMAT: &str = "jounce-sweep-shard";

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
pub struct SweepRequest {
    /// Lowest frequency of a frequency sweep \[Hz\].
    pub f_min: Option<f64>,
    /// Highest frequency of a frequency sweep \[Hz\].
    pub f_max: Option<f64>,
    /// A model parameter to sweep instead of the frequency (`elements[1].stiffness`,
    /// `amplitude`, ...).
    pub param: Option<String>,
    /// First value of `param`.
    pub from: Option<f64>,
    /// Last value of `param`.
    pub to: Option<f64>,
    /// Excitation frequency of a parameter sweep \[Hz\].
    pub freq_hz: Option<f64>,
    /// Road amplitude \[m\] (models other than the paper's car).
    pub amplitude: Option<f64>,
    /// Number of points, both ends included.
    pub points: usize,
    /// Integrator of the steady states.
    pub method: Method,
}

impl SweepPlan {
    /// The plan of `request` on `model`, every point checked before any work.
    pub fn new(model: &Model, r: &SweepRequest) -> Result<SweepPlan> {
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
        // Every point's model is checked before any work (errors name the parameter and the value).
        for i in 0..plan.len() {
            plan.point(i)?;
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

    /// The model and road of point `i` of a generic plan.
    fn point(&self, i: usize) -> Result<(VehicleSpec, HarmonicRoad)> {
        let SweepPlan {
            spec,
            amplitude,
            param,
            freq_hz,
            values,
            ..
        } = self;
        let v = values[i];
        Ok(match *freq_hz {
            None => (
                spec.clone(),
                HarmonicRoad {
                    amplitude: *amplitude,
                    freq_hz: check_freq("f_min/f_max", v)?,
                },
            ),
            Some(f) if param == "amplitude" => {
                check(
                    "from/to",
                    v,
                    0.0,
                    true,
                    super::MAX_AMPLITUDE,
                    "the swept amplitude must be finite, >= 0 and at most 1e6 m",
                )?;
                (
                    spec.clone(),
                    HarmonicRoad {
                        amplitude: v,
                        freq_hz: f,
                    },
                )
            }
            Some(f) => (
                set_param(spec, param, v)?,
                HarmonicRoad {
                    amplitude: *amplitude,
                    freq_hz: f,
                },
            ),
        })
    }

    /// The column names of `sweep.csv`.
    pub fn columns(&self) -> Result<Vec<String>> {
        let road = HarmonicRoad {
            amplitude: 0.0,
            freq_hz: 1.0,
        };
        let names = crate::with_vehicle!(&self.spec, road, |car, N| columns(&car).0);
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
        let road = HarmonicRoad {
            amplitude: 0.0,
            freq_hz: 1.0,
        };
        let (qs, units) = crate::with_vehicle!(spec, road, |car, N| columns(&car));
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
                crate::with_vehicle!(&spec, road, |car, N| {
                    match orbit_from_rest_with(&car, period, Some(&eigen), *method) {
                        Ok(orbit) => {
                            let stats =
                                orbit_statistics(&car, &orbit.solution, period).map_err(at)?;
                            for s in &stats {
                                row.extend_from_slice(&s[..3]);
                            }
                            let radius = orbit.spectral_radius();
                            row.push(radius);
                            row.push(1.0);
                            row.push(f64::from(u8::from(radius < 1.0)));
                            row.push(orbit.solution.events.len() as f64);
                            row.push(orbit.periods as f64);
                        }
                        // No periodic orbit found within the search's budget: the row says
                        // so (statistics and radius NaN, `converged` 0) and the sweep goes on.
                        Err(Error::SteadyStateNotConverged { periods, .. }) => {
                            let n = columns(&car).0.len();
                            row.extend(std::iter::repeat_n(f64::NAN, 3 * n + 1));
                            row.extend([0.0, 0.0, 0.0, periods as f64]);
                        }
                        Err(e) => return Err(at(e)),
                    }
                });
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

/// Top-level fields of a model description (a path starting with one of these is taken as
/// it stands; any other first name is looked up among the bodies, elements and tracks).
const TOP_FIELDS: [&str; 7] = [
    "name",
    "description",
    "gravity",
    "speed",
    "bodies",
    "tracks",
    "elements",
];

/// `path` with a leading body, element or track name (`damper.slopes[2]`, `body.mass`,
/// `front.x`) written as its index path (`elements[1].slopes[2]`); index paths and top-level
/// fields are returned as they are. `option` names the flag in errors.
pub fn index_path(spec: &VehicleSpec, path: &str, option: &'static str) -> Result<String> {
    let head_len = path.find(['.', '[']).unwrap_or(path.len());
    let (head, rest) = path.split_at(head_len);
    if TOP_FIELDS.contains(&head) {
        return Ok(path.to_string());
    }
    let bad = |why: &'static str| Error::InvalidOption {
        name: option,
        value: clip(path),
        why,
    };
    if !rest.starts_with('.') {
        return Err(bad(
            "expected a field of the model: NAME.FIELD (a body, element or track by name: damper.slopes[0], body.mass) or its index path (elements[1].stiffness, bodies[0].mass, gravity)",
        ));
    }
    let mut found = Vec::new();
    let lists: [(&str, Vec<&str>); 3] = [
        (
            "bodies",
            spec.bodies.iter().map(|b| b.name.as_str()).collect(),
        ),
        (
            "elements",
            spec.elements.iter().map(|e| e.name.as_str()).collect(),
        ),
        (
            "tracks",
            spec.tracks.iter().map(|t| t.name.as_str()).collect(),
        ),
    ];
    for (list, names) in &lists {
        for (i, n) in names.iter().enumerate() {
            if *n == head {
                found.push(format!("{list}[{i}]{rest}"));
            }
        }
    }
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(bad(
            "the model has no body, element or track of this name (see `jounce preset NAME` or the model file for the names)",
        )),
        _ => Err(bad(
            "this name is both a body's and an element's or a track's; give the index path (elements[1].stiffness, bodies[0].mass)",
        )),
    }
}

/// The unit of a model field by its last name (`front_damper.slopes[0]`: N s/m), as the
/// model file takes it; `-` for a name without one.
pub fn field_unit(path: &str) -> &'static str {
    let last = path.rsplit('.').next().unwrap_or(path);
    let key = last.split('[').next().unwrap_or(last);
    match key {
        "mass" => "kg",
        "pitch_inertia" | "roll_inertia" => "kg m^2",
        "stiffness" => "N/m",
        "damping" | "slopes" => "N s/m",
        "breakpoints" => "m/s",
        "clearance" | "x" | "y" | "points" => "m",
        "gravity" => "m/s^2",
        "speed" => "m/s",
        "amplitude" => "m",
        _ => "-",
    }
}

/// Set the number at `path` (`elements[1].stiffness`, or by name `damper.slopes[2]`,
/// `body.mass`) in a model description; errors name `--param`.
pub fn set_param(spec: &VehicleSpec, path: &str, value: f64) -> Result<VehicleSpec> {
    set_field(spec, path, value, "param")
}

/// [`set_param`] with errors naming `option` (`grid` for a study).
pub fn set_field(
    spec: &VehicleSpec,
    path: &str,
    value: f64,
    option: &'static str,
) -> Result<VehicleSpec> {
    let bad = |why: &'static str| Error::InvalidOption {
        name: option,
        value: clip(path),
        why,
    };
    let resolved = index_path(spec, path, option)?;
    let mut root = serde_json::to_value(spec).map_err(|_| bad("the model cannot be edited"))?;
    let mut node = &mut root;
    let parts: Vec<&str> = resolved.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((key, rest)) => (
                key,
                Some(
                    rest.trim_end_matches(']')
                        .parse::<usize>()
                        .map_err(|_| bad("an index must be a number: name[3]"))?,
                ),
            ),
            None => (*part, None),
        };
        let last = k + 1 == parts.len() && index.is_none();
        let obj = node
            .as_object_mut()
            .ok_or_else(|| bad("no such field in the model"))?;
        if last {
            // a missing optional field (a damping left out) may be given
            obj.insert(key.to_string(), serde_json::json!(value));
            break;
        }
        node = obj
            .get_mut(key)
            .ok_or_else(|| bad("no such field in the model"))?;
        if let Some(i) = index {
            node = node.get_mut(i).ok_or_else(|| bad("index out of range"))?;
            if k + 1 == parts.len() {
                if !node.is_number() {
                    return Err(bad("not a number"));
                }
                *node = serde_json::json!(value);
            }
        }
    }
    let edited: VehicleSpec = serde_json::from_value(root).map_err(|_| {
        bad("no such numeric field in the model (see `jounce preset NAME` for the names)")
    })?;
    crate::model::vehicle::file::check(&edited).map_err(|e| Error::InvalidModel {
        field: format!("{} = {value}", clip(path)),
        why: e.to_string(),
    })?;
    Ok(edited)
}

/// Part `index` (1-based) of `count` disjoint parts of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, `1..=count`.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// Parse `K/N` (1 <= K <= N <= [`MAX_SHARDS`]).
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = |why: &'static str| Error::InvalidOption {
            name: "shard",
            value: clip(s),
            why,
        };
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| bad("expected K/N: part K (counted from 1) of N"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K must be a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N must be a whole number"))?;
        if n == 0 || n > MAX_SHARDS {
            return Err(bad("N must be at least 1 and at most 100000"));
        }
        if k == 0 || k > n {
            return Err(bad("K must lie in 1..=N (parts are counted from 1)"));
        }
        Ok(Shard { index: k, count: n })
    }

    /// The points of a plan of `len` points this part computes: contiguous, disjoint, together
    /// all of them, sizes differing by at most one.
    pub fn range(&self, len: usize) -> Range<usize> {
        let (k, n) = (self.index - 1, self.count);
        (k * len / n)..((k + 1) * len / n)
    }

    /// Check that every part gets at least one point of a plan of `len` points.
    pub fn check(&self, len: usize) -> Result<()> {
        if self.count > len {
            return Err(Error::InvalidOption {
                name: "shard",
                value: format!("{}/{}", self.index, self.count),
                why: "more parts than sweep points; use at most {points} parts",
            });
        }
        Ok(())
    }
}

/// What a part's `shard.json` says about it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always `jounce-sweep-shard`.
    pub format: String,
    /// The table of the part: `sweep.csv` (a sweep's) or `study.csv` (a ride study's).
    #[serde(default = "sweep_file")]
    pub file: String,
    /// The version of jounce that wrote the part.
    pub jounce: String,
    /// The plan's [`SweepPlan::fingerprint`].
    pub plan: String,
    /// Which part.
    pub shard: Shard,
    /// Points of the whole sweep.
    pub points: usize,
    /// The part's first point (0-based).
    pub first: usize,
    /// Rows of the part's `sweep.csv`.
    pub rows: usize,
    /// CRC-32 of the part's `sweep.csv` (every byte, header included), 8 hex digits: `merge`
    /// refuses a part whose file no longer matches it (a value edited, rows swapped).
    pub crc32: String,
    /// Rows of the part that are unstable orbits ([`SweepPlan::unstable`]).
    #[serde(default)]
    pub unstable: usize,
    /// Rows of the part without a periodic orbit ([`SweepPlan::not_converged`]).
    #[serde(default)]
    pub not_converged: usize,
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

fn sweep_file() -> String {
    SWEEP_FILE.into()
}

/// The tables a part may hold ([`Manifest::file`]).
const PART_FILES: [&str; 2] = [SWEEP_FILE, super::grid::STUDY_FILE];

/// A new part's manifest `m`, completed with the checksum of the table `m.file` written
/// into `dir`, written as `dir/shard.json`.
pub fn seal(dir: &Path, mut m: Manifest) -> Result<Manifest> {
    let csv_path = dir.join(&m.file);
    let written = std::fs::read(&csv_path).map_err(io(&csv_path))?;
    m.crc32 = format!("{:08x}", crc32fast::hash(&written));
    let text = serde_json::to_string_pretty(&m).map_err(|e| Error::InvalidModel {
        field: "shard.json".into(),
        why: e.to_string(),
    })?;
    crate::io::write_text(&dir.join(SHARD_FILE), &(text + "\n"))?;
    Ok(m)
}

/// A fingerprint of a plan's JSON (FNV-1a, 64 bits, of the crate version and the JSON):
/// parts of one study carry the same one.
pub fn fingerprint(json: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in env!("CARGO_PKG_VERSION").bytes().chain(json.bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn shard_err(path: &Path, why: impl Into<String>) -> Error {
    Error::Shard {
        path: PathBuf::from(clip(&path.display().to_string())),
        why: why.into(),
    }
}

/// Read one line (at most [`MAX_LINE`] bytes) into `buf`; `false` at the end of the file.
fn read_line(r: &mut impl BufRead, buf: &mut Vec<u8>, path: &Path) -> Result<bool> {
    buf.clear();
    let n = r
        .by_ref()
        .take(MAX_LINE + 1)
        .read_until(b'\n', buf)
        .map_err(io(path))?;
    if n as u64 > MAX_LINE {
        return Err(shard_err(path, "a line is longer than 1 MiB"));
    }
    if n > 0 && buf.last() != Some(&b'\n') {
        return Err(shard_err(path, "the file ends inside a line (truncated?)"));
    }
    Ok(n > 0)
}

/// Open a file of a part, refusing anything but a regular file: opening a FIFO waits for a
/// writer (a merge would hang), and a device never ends.
fn open_regular(path: &Path) -> Result<std::fs::File> {
    crate::files::open_regular(path).map_err(|why| shard_err(path, why))
}

/// Read a part's manifest.
pub fn read_manifest(part: &Path) -> Result<Manifest> {
    let path = part.join(SHARD_FILE);
    if !path.exists() {
        return Err(shard_err(
            part,
            format!("no {SHARD_FILE}: not a part written by `jounce sweep|study --shard K/N`"),
        ));
    }
    // A regular file of bounded size in UTF-8, as every file the tool reads.
    let text = crate::files::read_text(&path, MAX_MANIFEST).map_err(|why| shard_err(&path, why))?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| {
        shard_err(
            &path,
            format!("not a shard manifest: {}", clip(&e.to_string())),
        )
    })?;
    if m.format != MANIFEST_FORMAT {
        return Err(shard_err(&path, "not a jounce shard manifest"));
    }
    if !PART_FILES.contains(&m.file.as_str()) {
        return Err(shard_err(
            &path,
            "names a table other than sweep.csv or study.csv",
        ));
    }
    Ok(m)
}

/// Join parts written by [`write_part`] or [`grid::write_part`](super::grid::write_part)
/// (given in any order) into the folder `dir`: their table (`sweep.csv` or `study.csv`) with
/// the header once, then every part's rows in part order — the bytes the unsharded run
/// writes — and the parts' `columns.csv` (which must be one file). Every part must come from the same plan,
/// each exactly once, all of them, unaltered (row counts, header and checksum checked).
/// Streams: memory does not grow with the sweep.
pub fn merge(parts: &[PathBuf], dir: &Path) -> Result<Merged> {
    let Some(first) = parts.first() else {
        return Err(Error::InvalidOption {
            name: "PART",
            value: "(none)".into(),
            why: "name the part folders to merge",
        });
    };
    let mut manifests = Vec::with_capacity(parts.len());
    for p in parts {
        manifests.push((read_manifest(p)?, p));
    }
    let m0 = manifests[0].0.clone();
    if m0.shard.count != parts.len() {
        let mut have: Vec<usize> = manifests.iter().map(|(m, _)| m.shard.index).collect();
        have.sort_unstable();
        have.dedup();
        let missing: Vec<String> = (1..=m0.shard.count)
            .filter(|k| have.binary_search(k).is_err())
            .take(20)
            .map(|k| k.to_string())
            .collect();
        return Err(shard_err(
            first,
            format!(
                "the study has {} parts and {} were given{}",
                m0.shard.count,
                parts.len(),
                if missing.is_empty() {
                    String::new()
                } else {
                    format!(" (missing: {})", missing.join(", "))
                }
            ),
        ));
    }
    let mut seen = vec![false; m0.shard.count];
    let ours = env!("CARGO_PKG_VERSION");
    for (m, p) in &manifests {
        if m.jounce != ours {
            return Err(shard_err(
                p,
                format!(
                    "was written by jounce {}, and this is jounce {ours}: another version may compute other bytes; compute every part with one version",
                    m.jounce
                ),
            ));
        }
        if m.plan != m0.plan || m.jounce != m0.jounce || m.points != m0.points || m.file != m0.file
        {
            return Err(shard_err(
                p,
                format!(
                    "comes from another study (plan {} of jounce {}, {} points) than {} (plan {} of jounce {}, {} points)",
                    m.plan,
                    m.jounce,
                    m.points,
                    clip(&first.display().to_string()),
                    m0.plan,
                    m0.jounce,
                    m0.points
                ),
            ));
        }
        if m.shard.count != m0.shard.count || m.shard.index == 0 || m.shard.index > m.shard.count {
            return Err(shard_err(p, "its part number does not fit the study's"));
        }
        if std::mem::replace(&mut seen[m.shard.index - 1], true) {
            return Err(shard_err(
                p,
                format!("part {}/{} is given twice", m.shard.index, m.shard.count),
            ));
        }
        let range = m.shard.range(m.points);
        if m.first != range.start || m.rows != range.len() {
            return Err(shard_err(p, "its manifest does not match its part number"));
        }
    }
    manifests.sort_by_key(|(m, _)| m.shard.index);
    let out = &dir.join(&m0.file);
    let mut w = create(out)?;
    let mut header: Option<Vec<u8>> = None;
    let mut line = Vec::new();
    let mut total = 0usize;
    for (m, p) in &manifests {
        let path = p.join(&m.file);
        let f = open_regular(&path)?;
        let mut r = BufReader::new(f);
        let mut crc = crc32fast::Hasher::new();
        if !read_line(&mut r, &mut line, &path)? {
            return Err(shard_err(&path, "empty file"));
        }
        crc.update(&line);
        match &header {
            None => {
                w.write_all(&line).map_err(io(out))?;
                header = Some(line.clone());
            }
            Some(h) if *h != line => {
                return Err(shard_err(&path, "its header differs from the first part's"));
            }
            Some(_) => {}
        }
        let mut rows = 0usize;
        while read_line(&mut r, &mut line, &path)? {
            rows += 1;
            if rows > m.rows {
                break;
            }
            crc.update(&line);
            w.write_all(&line).map_err(io(out))?;
        }
        if rows != m.rows {
            return Err(shard_err(
                &path,
                format!(
                    "holds {rows}{} rows where its manifest says {}",
                    if rows > m.rows { "+" } else { "" },
                    m.rows
                ),
            ));
        }
        if format!("{:08x}", crc.finalize()) != m.crc32 {
            return Err(shard_err(
                &path,
                "was altered after it was written: it no longer matches the checksum in its shard.json",
            ));
        }
        total += rows;
    }
    w.flush().map_err(io(out))?;
    w.get_ref().sync_all().map_err(io(out))?;
    // The column documentation: every part's is the same file (one plan, one version).
    let mut docs: Option<Vec<u8>> = None;
    for (_, p) in &manifests {
        let path = p.join(crate::io::COLUMNS_FILE);
        let mut bytes = Vec::new();
        open_regular(&path)?
            .take(MAX_LINE + 1)
            .read_to_end(&mut bytes)
            .map_err(io(&path))?;
        if bytes.len() as u64 > MAX_LINE {
            return Err(shard_err(
                &path,
                "larger than 1 MiB: not a jounce columns.csv",
            ));
        }
        match &docs {
            None => docs = Some(bytes),
            Some(d) if *d != bytes => {
                return Err(shard_err(
                    &path,
                    "differs from the first part's columns.csv",
                ));
            }
            Some(_) => {}
        }
    }
    let cols = dir.join(crate::io::COLUMNS_FILE);
    let mut c = create(&cols)?;
    c.write_all(docs.as_deref().unwrap_or_default())
        .and_then(|_| c.flush())
        .map_err(io(&cols))?;
    Ok(Merged {
        file: m0.file.clone(),
        rows: total,
        unstable: manifests.iter().map(|(m, _)| m.unstable).sum(),
        not_converged: manifests.iter().map(|(m, _)| m.not_converged).sum(),
    })
}

/// What [`merge`] joined.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Merged {
    /// The table written (`sweep.csv` or `study.csv`).
    pub file: String,
    /// Rows written.
    pub rows: usize,
    /// Of them, unstable orbits (the parts' manifests' sum).
    pub unstable: usize,
    /// Of them, points without a periodic orbit (the parts' manifests' sum).
    pub not_converged: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plan carried as JSON (to Python, to Dask workers) holds the very values of the plan
    /// it came from: the rows a task computes are the rows the CLI computes.
    #[test]
    fn a_plan_through_json_keeps_every_value_bit_for_bit() {
        let spec = crate::model::vehicle::presets::quarter_car_stops();
        let model = Model::from(spec);
        let paper = Model::preset("paper").unwrap();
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

    #[test]
    fn shards_cover_every_point_once() {
        for len in [2usize, 3, 7, 100, 101] {
            for n in 1..=len.min(13) {
                let mut next = 0;
                for k in 1..=n {
                    let r = Shard { index: k, count: n }.range(len);
                    assert_eq!(r.start, next);
                    assert!(!r.is_empty());
                    next = r.end;
                }
                assert_eq!(next, len);
            }
        }
    }

    #[test]
    fn shard_flags_are_checked() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        for bad in ["0/4", "5/4", "1/0", "x/2", "2", "1/100001", "-1/3", ""] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("shard"), "{bad}: {e}");
        }
        assert!(Shard { index: 1, count: 5 }.check(4).is_err());
    }
}
