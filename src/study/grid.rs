//! Ride studies: the ISO 2631-1 ride metrics of a vehicle over a grid of model parameters and
//! speeds, each the mean and the standard deviation over several seeds of a random road.
//!
//! A [`RideStudy`] is a list of independent points (one per combination of the grid's values
//! and a speed, the first axis varying slowest and the speed fastest); every point is a
//! plain [`ride`](super::ride) of the modified model per seed, so a row's metrics are, bit
//! for bit, those of `jounce ride` on the model file with the same values written in.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::clip;
use crate::model::vehicle::VehicleSpec;
use crate::{Error, Result};

use super::ModelSource;
use super::fields::{check_edited, edit_field, field_unit};
use super::ride::{RideRequest, prepare};
pub use super::shard::STUDY_FILE;
use super::shard::{MANIFEST_FORMAT, Manifest, Shard, fingerprint, seal};

/// Most grid axes of one study.
pub const MAX_AXES: usize = 8;
/// Most values on one axis, speeds and seeds each.
pub const MAX_VALUES: usize = 10_000;
/// Most rides of one study (points times seeds).
pub const MAX_RUNS: usize = 100_000;
/// Most output-grid rows of all the rides of a study together (a budget of some hours).
pub const MAX_STUDY_SAMPLES: f64 = 1e9;

/// One axis of the grid: a model field and the values it takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The field, as [`set_param`](super::fields::set_param) takes it (`damper.slopes[2]`, `elements[1].stiffness`,
    /// `body.mass`).
    pub path: String,
    /// Its values, in order.
    pub values: Vec<f64>,
}

fn bad_grid(s: &str, why: &'static str) -> Error {
    Error::InvalidOption {
        name: "grid",
        value: clip(s),
        why,
    }
}

impl Axis {
    /// An axis as typed: `PATH=FROM:TO:N` (`N` values spaced evenly from `FROM` to `TO`, both
    /// included; `N` = 1 takes `FROM`) or `PATH=V1,V2,...` (these values).
    pub fn parse(s: &str) -> Result<Axis> {
        let (path, spec) = s.split_once('=').ok_or_else(|| {
            bad_grid(
                s,
                "expected PATH=FROM:TO:N or PATH=V1,V2,... (e.g. damper.slopes[0]=800:2400:5)",
            )
        })?;
        let path = path.trim();
        if path.is_empty() {
            return Err(bad_grid(s, "the model field before `=` is missing"));
        }
        let num = |t: &str| -> Result<f64> {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad_grid(s, "every value must be a finite number"))
        };
        let values = if spec.contains(':') {
            let parts: Vec<&str> = spec.split(':').collect();
            if parts.len() != 3 {
                return Err(bad_grid(s, "a range is FROM:TO:N (three fields)"));
            }
            let (from, to) = (num(parts[0])?, num(parts[1])?);
            let n: usize = parts[2]
                .trim()
                .parse()
                .map_err(|_| bad_grid(s, "N (the number of values) must be a whole number"))?;
            if n == 0 || n > MAX_VALUES {
                return Err(bad_grid(s, "N must be at least 1 and at most 10000"));
            }
            if n == 1 {
                vec![from]
            } else {
                (0..n)
                    .map(|i| {
                        if i == n - 1 {
                            to
                        } else {
                            from + (to - from) * i as f64 / (n - 1) as f64
                        }
                    })
                    .collect()
            }
        } else {
            let v = spec.split(',').map(num).collect::<Result<Vec<f64>>>()?;
            if v.len() > MAX_VALUES {
                return Err(bad_grid(s, "at most 10000 values on one axis"));
            }
            v
        };
        Ok(Axis {
            path: path.to_string(),
            values,
        })
    }
}

/// Seeds as typed: `S` (one), `S1..S2` (every seed from `S1` to `S2`, both included) or
/// `S1,S2,...`; errors name the option `name` (`seeds`, `right_seeds`).
pub fn parse_seeds(s: &str, name: &'static str) -> Result<Vec<u64>> {
    let bad = |why: &'static str| Error::InvalidOption {
        name,
        value: clip(s),
        why,
    };
    let one = |t: &str| -> Result<u64> {
        t.trim()
            .parse::<u64>()
            .map_err(|_| bad("a seed is a whole number from 0 to 18446744073709551615"))
    };
    let seeds = if let Some((a, b)) = s.split_once("..") {
        let (a, b) = (one(a)?, one(b)?);
        if b < a {
            return Err(bad("the range S1..S2 is empty (S2 below S1)"));
        }
        if b - a >= MAX_VALUES as u64 {
            return Err(bad("at most 10000 seeds"));
        }
        (a..=b).collect()
    } else {
        let v = s.split(',').map(one).collect::<Result<Vec<u64>>>()?;
        if v.len() > MAX_VALUES {
            return Err(bad("at most 10000 seeds"));
        }
        v
    };
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    if sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err(bad("a seed is given twice (its ride would count twice)"));
    }
    Ok(seeds)
}

/// Speeds as typed: `V` or `V1,V2,...` \[m/s\] (each checked as `ride` checks its speed).
pub fn parse_speeds(s: &str) -> Result<Vec<f64>> {
    let v = s
        .split(',')
        .map(|t| {
            t.trim().parse::<f64>().map_err(|_| Error::InvalidOption {
                name: "speed",
                value: clip(s),
                why: "expected a speed or speeds separated by commas [m/s]",
            })
        })
        .collect::<Result<Vec<f64>>>()?;
    if v.len() > MAX_VALUES {
        return Err(Error::InvalidOption {
            name: "speed",
            value: clip(s),
            why: "at most 10000 speeds",
        });
    }
    Ok(v)
}

/// A ride study: every ride it runs and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RideStudy {
    /// The model the grid's values are written into.
    pub spec: VehicleSpec,
    /// The ride of every point (its `speed` and `seed` are the point's).
    pub ride: RideRequest,
    /// The grid (may be empty: a study over speeds and seeds alone).
    pub axes: Vec<Axis>,
    /// The speeds \[m/s\].
    pub speeds: Vec<f64>,
    /// The seeds of the random road.
    pub seeds: Vec<u64>,
    /// The seeds of the right-hand tracks (tracks whose name contains `right`), one per
    /// seed and paired with it in order; `None`: every track runs in the seed's path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_seeds: Option<Vec<u64>>,
}

/// Rows of a study ([`RideStudy::rows`]) with the metrics they hold.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRows {
    /// The metrics, in the rows' order: name, unit, description.
    pub metrics: Vec<(String, &'static str, String)>,
    /// One row per point: the axes' values, the speed, then every metric's mean and standard
    /// deviation over the seeds.
    pub rows: Vec<Vec<f64>>,
}

impl RideStudy {
    /// A checked study: the template `ride` (every field but `speed` and `seed`), the grid,
    /// the speeds and the seeds. Every point's model and every speed's ride are checked
    /// before any ride runs (errors name the field and the value).
    pub fn new(
        model: &ModelSource,
        ride: &RideRequest,
        axes: Vec<Axis>,
        speeds: Vec<f64>,
        seeds: Vec<u64>,
    ) -> Result<RideStudy> {
        if axes.len() > MAX_AXES {
            return Err(Error::InvalidOption {
                name: "grid",
                value: format!("{} axes", axes.len()),
                why: "at most 8 grid axes",
            });
        }
        for (i, a) in axes.iter().enumerate() {
            if a.values.is_empty() {
                return Err(bad_grid(&a.path, "an axis needs at least one value"));
            }
            if axes[..i].iter().any(|b| b.path == a.path) {
                return Err(bad_grid(&a.path, "the same field is on two axes"));
            }
            if a.path == "speed" {
                return Err(bad_grid(
                    &a.path,
                    "the speed is given by {speed}, not on the grid",
                ));
            }
        }
        if speeds.is_empty() {
            return Err(Error::InvalidOption {
                name: "speed",
                value: "(none)".into(),
                why: "give at least one speed [m/s]",
            });
        }
        if seeds.is_empty() {
            return Err(Error::InvalidOption {
                name: "seeds",
                value: "(none)".into(),
                why: "give at least one seed",
            });
        }
        if seeds.len() > 1 && !ride.road.starts_with("iso8608:") {
            return Err(Error::InvalidOption {
                name: "seeds",
                value: format!("{} seeds", seeds.len()),
                why: "several seeds apply to a random road (iso8608:CLASS) only: every other road is the same for every seed",
            });
        }
        if ride.right_seed.is_some() {
            return Err(Error::InvalidOption {
                name: "right_seed",
                value: format!("{:?}", ride.right_seed),
                why: "a study takes one right-hand seed per seed: give {right_seeds}",
            });
        }
        let study = RideStudy {
            spec: model.spec.clone(),
            ride: ride.clone(),
            axes,
            speeds,
            seeds,
            right_seeds: None,
        };
        study.checked(model)
    }

    /// The study with the right-hand tracks in paths of their own: `right_seeds[k]` is the
    /// seed of the tracks whose name contains `right` in the ride of `seeds[k]` (as `ride
    /// --right-seed`). As many as the seeds; a random road and a right-hand track needed.
    pub fn with_right_seeds(self, model: &ModelSource, right_seeds: Vec<u64>) -> Result<RideStudy> {
        if right_seeds.len() != self.seeds.len() {
            return Err(Error::InvalidOption {
                name: "right_seeds",
                value: format!(
                    "{} right-hand seed(s) for {} seed(s)",
                    right_seeds.len(),
                    self.seeds.len()
                ),
                why: "give one right-hand seed per seed (paired in order)",
            });
        }
        let bad = |why| Error::InvalidOption {
            name: "right_seeds",
            value: clip(&format!("{right_seeds:?}")),
            why,
        };
        if !self.ride.road.starts_with("iso8608:") {
            return Err(bad(
                "right-hand seeds apply to a random road (iso8608:CLASS) only",
            ));
        }
        if !self.spec.tracks.iter().any(|t| t.name.contains("right")) {
            return Err(bad(
                "the model has no track whose name contains `right` (they would change nothing)",
            ));
        }
        RideStudy {
            right_seeds: Some(right_seeds),
            ..self
        }
        .checked(model)
    }

    /// `self` once its size, budget and every point's model are checked.
    fn checked(self, model: &ModelSource) -> Result<RideStudy> {
        let study = self;
        let ride = &study.ride;
        let points = study
            .axes
            .iter()
            .try_fold(study.speeds.len(), |n, a| n.checked_mul(a.values.len()));
        let runs = points.and_then(|p| p.checked_mul(study.seeds.len()));
        if runs.is_none_or(|r| r > MAX_RUNS) {
            return Err(Error::InvalidOption {
                name: "grid",
                value: format!(
                    "{} rides",
                    runs.map_or("more than 2^64".to_string(), |r| r.to_string())
                ),
                why: "a study runs at most 100000 rides (grid points times speeds times seeds); split it with {shard} or narrow the grid",
            });
        }
        // Every speed's ride on the unmodified model (the road, the length, the grid
        // spacing), and its share of the budget of output rows.
        let mut samples = 0.0;
        for &v in &study.speeds {
            let setup = prepare(model, &study.request(v, 0))?;
            samples += setup.t_end / ride.dt;
        }
        let per_speed = (study.len() / study.speeds.len()) as f64 * study.seeds.len() as f64;
        if samples * per_speed > MAX_STUDY_SAMPLES {
            return Err(Error::InvalidOption {
                name: "length",
                value: clip(&format!("{}", ride.length)),
                why: "the study's rides together exceed 1e9 output rows (length / speed / dt per ride); shorten the road, raise {dt}, or narrow the grid",
            });
        }
        // Each grid point once (the speed varies fastest and does not change the model).
        for i in (0..study.len()).step_by(study.speeds.len()) {
            study.point_spec(i)?;
        }
        Ok(study)
    }

    /// Number of points (rows).
    pub fn len(&self) -> usize {
        self.axes
            .iter()
            .fold(self.speeds.len(), |n, a| n * a.values.len())
    }

    /// Whether the study has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid values and the speed of point `i` (the speed varies fastest, the first axis
    /// slowest).
    pub fn point(&self, i: usize) -> (Vec<f64>, f64) {
        let mut rest = i;
        let speed = self.speeds[rest % self.speeds.len()];
        rest /= self.speeds.len();
        let mut values = vec![0.0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            values[k] = a.values[rest % a.values.len()];
            rest /= a.values.len();
        }
        (values, speed)
    }

    /// The model of point `i`: the grid's values written into the model, checked once all
    /// are written (an error names every value).
    pub fn point_spec(&self, i: usize) -> Result<VehicleSpec> {
        let (values, _) = self.point(i);
        let spec = self.edited_spec(&values)?;
        let edits: Vec<(&str, f64)> = self
            .axes
            .iter()
            .zip(&values)
            .map(|(a, &v)| (a.path.as_str(), v))
            .collect();
        check_edited(&spec, &edits)?;
        Ok(spec)
    }

    /// The model with the grid values `values` written in, unchecked (the ride's assembly
    /// checks it).
    fn edited_spec(&self, values: &[f64]) -> Result<VehicleSpec> {
        let mut spec = self.spec.clone();
        for (a, &v) in self.axes.iter().zip(values) {
            spec = edit_field(&spec, &a.path, v, "grid")?;
        }
        Ok(spec)
    }

    /// The ride of one speed and the `k`-th seed (with its right-hand seed).
    fn request(&self, speed: f64, k: usize) -> RideRequest {
        RideRequest {
            speed,
            seed: self.seeds[k],
            right_seed: self.right_seeds.as_ref().map(|r| r[k]),
            ..self.ride.clone()
        }
    }

    /// The names of the first columns (the axes' paths, then `speed_m_s`).
    pub fn key_columns(&self) -> Vec<String> {
        let mut names: Vec<String> = self.axes.iter().map(|a| a.path.clone()).collect();
        names.push("speed_m_s".into());
        names
    }

    /// The rows of points `range`, in order; the rides (points times seeds) run in parallel,
    /// `progress` is called once per ride done. Every ride must report the same metrics
    /// (a grid value that changes which metrics exist is refused, naming the point).
    pub fn rows(&self, range: Range<usize>, progress: &(dyn Fn() + Sync)) -> Result<StudyRows> {
        if range.start > range.end || range.end > self.len() {
            return Err(Error::InvalidOption {
                name: "range",
                value: format!("{}..{}", range.start, range.end),
                why: "must lie inside the study's points",
            });
        }
        let seeds = self.seeds.len();
        let runs: Vec<(usize, usize)> = range
            .clone()
            .flat_map(|i| (0..seeds).map(move |k| (i, k)))
            .collect();
        let at = |i: usize, e: Error| match e {
            Error::Cancelled => e,
            e => Error::AtPoint {
                point: self.describe(i),
                source: Box::new(e),
            },
        };
        // Per ride only its values and a hash of its metrics' names (100000 rides of two
        // dozen metrics, with their names and descriptions, would hold some hundreds of MB);
        // the first ride also gives the names, units and descriptions.
        type Named = Vec<(String, &'static str, String)>;
        let names_hash = |ms: &[crate::analysis::ride::Metric]| {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            for m in ms {
                m.name.hash(&mut h);
            }
            h.finish()
        };
        let reports = runs
            .par_iter()
            .enumerate()
            .map(|(r, &(i, k))| -> Result<(Vec<f64>, u64, Option<Named>)> {
                let (values, speed) = self.point(i);
                let model = ModelSource::from(self.edited_spec(&values).map_err(|e| at(i, e))?);
                let setup = prepare(&model, &self.request(speed, k)).map_err(|e| at(i, e))?;
                let report = setup.run(None).map_err(|e| at(i, e))?;
                progress();
                let named = (r == 0).then(|| {
                    report
                        .metrics
                        .iter()
                        .map(|m| (m.name.clone(), m.unit, m.description.clone()))
                        .collect()
                });
                let values = report.metrics.iter().map(|m| m.value).collect();
                Ok((values, names_hash(&report.metrics), named))
            })
            .collect::<Result<Vec<_>>>()?;
        let Some((_, hash0, Some(metrics))) = reports.first().cloned() else {
            return Ok(StudyRows {
                metrics: Vec::new(),
                rows: Vec::new(),
            });
        };
        let mut rows = Vec::with_capacity(range.len());
        for (k, i) in range.enumerate() {
            let group = &reports[k * seeds..(k + 1) * seeds];
            if group
                .iter()
                .any(|g| g.1 != hash0 || g.0.len() != metrics.len())
            {
                return Err(Error::AtPoint {
                    point: self.describe(i),
                    source: Box::new(Error::InvalidModel {
                        field: "grid".into(),
                        why: "this point's ride reports other metrics than the study's first point (a grid value changes which metrics exist, e.g. gravity 0 removes the tyre load ratio)".into(),
                    }),
                });
            }
            let (values, speed) = self.point(i);
            let mut row = values;
            row.push(speed);
            for m in 0..metrics.len() {
                let xs: Vec<f64> = group.iter().map(|g| g.0[m]).collect();
                let (mean, std) = mean_std(&xs);
                row.push(mean);
                row.push(std);
            }
            rows.push(row);
        }
        Ok(StudyRows { metrics, rows })
    }

    /// Point `i` as an error names it.
    fn describe(&self, i: usize) -> String {
        let (values, speed) = self.point(i);
        let mut s = String::new();
        for (a, v) in self.axes.iter().zip(values) {
            let _ = write!(s, "{} = {v}, ", a.path);
        }
        let _ = write!(s, "speed {speed} m/s (point {} of {})", i + 1, self.len());
        s
    }

    /// The column names of `study.csv` for `metrics` ([`StudyRows::metrics`]).
    pub fn columns(&self, metrics: &[(String, &'static str, String)]) -> Vec<String> {
        let mut names = self.key_columns();
        for (m, _, _) in metrics {
            names.push(format!("{m}.mean"));
            names.push(format!("{m}.std"));
        }
        names
    }

    /// What every column of `study.csv` means, with its unit.
    pub fn column_docs(&self, metrics: &[(String, &'static str, String)]) -> crate::io::ColumnDocs {
        let mut d = crate::io::ColumnDocs::new();
        for a in &self.axes {
            let m = format!("the model field {}", a.path);
            d.add(STUDY_FILE, &a.path, field_unit(&a.path), &m);
        }
        d.add(STUDY_FILE, "speed_m_s", "m/s", "forward speed");
        let n = self.seeds.len();
        for (name, unit, what) in metrics {
            let mean = format!("{what}: mean over {n} seed(s)");
            d.add(STUDY_FILE, &format!("{name}.mean"), unit, &mean);
            let std = format!(
                "{what}: sample standard deviation over {n} seed(s) (n - 1 in the denominator; NaN with one seed)"
            );
            d.add(STUDY_FILE, &format!("{name}.std"), unit, &std);
        }
        d
    }

    /// `study.csv`'s text: the header, then every row (shortest round-trip floats).
    pub fn csv(&self, rows: &StudyRows) -> String {
        let mut text = self.columns(&rows.metrics).join(",");
        text.push('\n');
        let mut fmt = ryu::Buffer::new();
        for r in &rows.rows {
            for (k, &v) in r.iter().enumerate() {
                if k > 0 {
                    text.push(',');
                }
                text.push_str(fmt.format(v));
            }
            text.push('\n');
        }
        text
    }

    /// Write `rows` into the folder `dir`: `study.csv` ([`csv`](Self::csv)) and
    /// `columns.csv` ([`column_docs`](Self::column_docs)).
    pub fn write_folder(&self, dir: &Path, rows: &StudyRows) -> Result<()> {
        crate::io::write_text(&dir.join(STUDY_FILE), &self.csv(rows))?;
        self.column_docs(&rows.metrics).write(dir)
    }

    /// A fingerprint of the study (its JSON and the crate version): parts of one study
    /// carry the same one.
    pub fn fingerprint(&self) -> Result<String> {
        Ok(fingerprint(&self.to_json()?))
    }

    /// The plan as JSON (what [`RideStudy::from_json`] reads back; what Dask tasks carry).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string(self).map_err(|e| Error::InvalidModel {
            field: "study".into(),
            why: e.to_string(),
        })
    }

    /// A study from its JSON, its model checked (each point is checked when its rows are
    /// computed).
    pub fn from_json(text: &str) -> Result<RideStudy> {
        let s: RideStudy = serde_json::from_str(text).map_err(|e| Error::InvalidModel {
            field: "study".into(),
            why: clip(&e.to_string()),
        })?;
        crate::model::vehicle::file::check(&s.spec)?;
        if s.speeds.is_empty()
            || s.seeds.is_empty()
            || s.len() * s.seeds.len() > MAX_RUNS
            || s.right_seeds
                .as_ref()
                .is_some_and(|r| r.len() != s.seeds.len())
        {
            return Err(Error::InvalidModel {
                field: "study".into(),
                why:
                    "no speed, no seed, more than 100000 rides, or not one right-hand seed per seed"
                        .into(),
            });
        }
        Ok(s)
    }
}

/// Compute part `shard` of `study` and write it into `dir` as `study.csv` (with the full
/// header), `columns.csv` and `shard.json`, for [`merge`](super::shard::merge); returns the
/// manifest and the part's rows.
pub fn write_part(
    study: &RideStudy,
    shard: Shard,
    dir: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<(Manifest, StudyRows)> {
    shard.check(study.len())?;
    let range = shard.range(study.len());
    let rows = study.rows(range.clone(), progress)?;
    study.write_folder(dir, &rows)?;
    let m = seal(
        dir,
        Manifest {
            format: MANIFEST_FORMAT.into(),
            file: STUDY_FILE.into(),
            jounce: env!("CARGO_PKG_VERSION").into(),
            plan: study.fingerprint()?,
            shard,
            points: study.len(),
            first: range.start,
            rows: rows.rows.len(),
            crc32: String::new(),
            unstable: 0,
            not_converged: 0,
        },
    )?;
    Ok((m, rows))
}

/// Mean and sample standard deviation (`n - 1`; NaN for one value), summed in order.
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (mean, f64::NAN);
    }
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests;
