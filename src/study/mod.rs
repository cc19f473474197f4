//! Studies: the jobs that the `jounce` command line and the Python package both run, from a
//! model source and plain options to tables in memory.
//!
//! Each front end only parses its own input (flags, keyword arguments) and presents the
//! result (files, NumPy arrays); the checks, the run and the layout of every table live here
//! once, so the two give the same numbers and the same error messages. Errors name options by
//! their identifiers (`freq_hz`); each front end spells them its own way
//! ([`Error::render`](crate::Error::render): `--freq-hz` on the command line, `freq_hz` in
//! Python).
//!
//! - [`ModelSource`]: a preset, a model file or a quarter-car parameter file, as a vehicle.
//! - [`simulate`]: a run from rest kept in memory, with a row cap.
//! - [`steady`]: the periodic steady state of any model: statistics and Floquet multipliers.
//! - [`sweep`]: steady-state sweeps over frequency or any model parameter, split into shards
//!   that run anywhere (batch jobs, Dask) and merge into the unsharded file byte for byte.
//! - [`ride`]: a vehicle over a road at a speed (ISO 2631-1 metrics).
//! - [`grid`]: ride studies, the ride metrics over a grid of model fields and speeds,
//!   averaged over seeds.

pub mod fields;
pub mod frf;
pub mod grid;
pub mod modes;
pub mod ride;
pub mod shard;
pub mod simulate;
pub mod steady;
pub mod sweep;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::clip;
use crate::integrators::MIN_RTOL;
use crate::integrators::Method;
use crate::model::Declared;
use crate::model::vehicle::{
    HarmonicRoad, OnVehicle, Vehicle, VehicleSpec, file, presets, with_vehicle,
};
use crate::model::{QuarterCarParams, load_params};
use crate::{Error, Result};

/// The presets, in the order `jounce preset --list` shows them.
pub const PRESET_NAMES: [&str; 9] = [
    "paper",
    "paper-as-printed",
    "quarter-car-stops",
    "half-car",
    "full-car",
    "half-car-seat",
    "quarter-car-friction",
    "quarter-car-skyhook",
    "quarter-car-skyhook-100hz",
];

/// Highest excitation frequency accepted \[Hz\].
pub const MAX_FREQ_HZ: f64 = 1e5;
/// Longest simulated time accepted \[s\].
pub const MAX_T_END: f64 = 1e9;
/// Largest road amplitude accepted \[m\].
pub const MAX_AMPLITUDE: f64 = 1e6;

/// What a study runs on: a vehicle model, with the road amplitude it takes when none is
/// given.
///
/// The paper's car is the `paper` vehicle preset like any other model (`presets::paper` of
/// its parameters); it works in units of its road amplitude, so its amplitude defaults to 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSource {
    /// The vehicle.
    pub spec: VehicleSpec,
    /// The road amplitude of a harmonic study when none is given \[m\] (`None`: it must be
    /// given). 1 for the paper's car and quarter-car parameter files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default_amplitude: Option<f64>,
}

impl ModelSource {
    /// A built-in model: `paper`, `paper-as-printed` (the paper's car with the values of the
    /// paper's text), `quarter-car-stops`, `half-car`, `full-car`.
    pub fn preset(name: &str) -> Result<ModelSource> {
        if name == "paper-as-printed" {
            let mut spec = presets::paper(&QuarterCarParams::paper_as_printed());
            spec.name = name.into();
            return Ok(ModelSource::paper_units(spec));
        }
        let spec = presets::preset(name).map_err(|_| Error::InvalidOption {
            name: "preset",
            value: clip(name),
            why: "unknown preset (known: paper, paper-as-printed, quarter-car-stops, half-car, full-car, half-car-seat, quarter-car-friction, quarter-car-skyhook, quarter-car-skyhook-100hz)",
        })?;
        Ok(if name == "paper" {
            ModelSource::paper_units(spec)
        } else {
            ModelSource::from(spec)
        })
    }

    /// The paper's car (or another quarter car of its form) in units of its road amplitude.
    fn paper_units(spec: VehicleSpec) -> ModelSource {
        ModelSource {
            spec,
            default_amplitude: Some(1.0),
        }
    }

    /// A model file (TOML, or JSON by a `.json` extension); errors name the field and line.
    pub fn load(path: &Path) -> Result<ModelSource> {
        Ok(ModelSource::from(file::load_model(path)?))
    }

    /// A quarter-car parameter file (`m1`, `m2`, `c1`, `k1`, `k2`, `c2_compression`,
    /// `c2_rebound`): the `paper` preset with these values, in units of its road amplitude.
    pub fn load_params(path: &Path) -> Result<ModelSource> {
        let params = load_params(path)?;
        params.validate()?;
        Ok(ModelSource::paper_units(presets::paper(&params)))
    }

    /// A model given as the JSON of [`ModelSource::to_json`], checked as a file would be.
    pub fn from_json(text: &str) -> Result<ModelSource> {
        let bad = |why: String| Error::InvalidModel {
            field: "model".into(),
            why,
        };
        if text.len() as u64 > file::MAX_MODEL_BYTES {
            return Err(bad("the model's JSON is larger than 1 MiB".into()));
        }
        let m: ModelSource = serde_json::from_str(text).map_err(|e| bad(clip(&e.to_string())))?;
        file::check(&m.spec)?;
        if let Some(a) = m.default_amplitude {
            road_amplitude(Some(a))?;
        }
        Ok(m)
    }

    /// The model as JSON (what [`ModelSource::from_json`] reads back).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string(self).map_err(|e| Error::InvalidModel {
            field: "model".into(),
            why: e.to_string(),
        })
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The road amplitude of a harmonic study \[m\]: `given`, else the model's default, checked
    /// (finite, >= 0, at most [`MAX_AMPLITUDE`]); an error naming `--amplitude` when neither
    /// is there.
    pub fn amplitude(&self, given: Option<f64>) -> Result<f64> {
        road_amplitude(given.or(self.default_amplitude))
    }
}

impl From<VehicleSpec> for ModelSource {
    /// A vehicle whose studies must be given their road amplitude.
    fn from(spec: VehicleSpec) -> ModelSource {
        ModelSource {
            spec,
            default_amplitude: None,
        }
    }
}

/// Check a number: finite and inside `(lo, hi]` (or `[lo, hi]` when `lo_inclusive`); the
/// error names the option.
pub fn check(
    name: &'static str,
    v: f64,
    lo: f64,
    lo_inclusive: bool,
    hi: f64,
    why: &'static str,
) -> Result<f64> {
    let above = if lo_inclusive { v >= lo } else { v > lo };
    if v.is_finite() && above && v <= hi {
        Ok(v)
    } else {
        Err(Error::InvalidOption {
            name,
            value: clip(&format!("{v}")),
            why,
        })
    }
}

/// Check an excitation frequency: finite, > 0, at most [`MAX_FREQ_HZ`].
pub fn check_freq(name: &'static str, v: f64) -> Result<f64> {
    check(
        name,
        v,
        0.0,
        false,
        MAX_FREQ_HZ,
        "must be finite, > 0 and at most 1e5 Hz",
    )
}

/// The road amplitude of a vehicle model \[m\] (required there; 0 for a flat road).
pub fn road_amplitude(amplitude: Option<f64>) -> Result<f64> {
    let Some(a) = amplitude else {
        return Err(Error::InvalidOption {
            name: "amplitude",
            value: "(missing)".into(),
            why: "required for this model: the road amplitude [m] (0 for a flat road)",
        });
    };
    check(
        "amplitude",
        a,
        0.0,
        true,
        MAX_AMPLITUDE,
        "must be finite, >= 0 and at most 1e6 m",
    )
}

/// Names and units of a model's states, then its outputs.
pub fn columns<S: crate::model::Labelled<N>, const N: usize>(
    car: &S,
) -> (Vec<String>, Vec<String>) {
    let mut names = car.state_names();
    names.extend(car.output_names());
    let mut units = car.state_units();
    units.extend(car.output_docs().into_iter().map(|d| d.0));
    (names, units)
}

/// [`columns`] of `spec`'s vehicle (assembled for a still road).
pub fn model_columns(spec: &VehicleSpec) -> Result<(Vec<String>, Vec<String>)> {
    struct Columns;
    impl OnVehicle for Columns {
        type Output = (Vec<String>, Vec<String>);
        fn run<const N: usize, const W: usize>(
            self,
            car: Declared<Vehicle<N>, N>,
        ) -> Result<Self::Output> {
            Ok(columns(&car))
        }
    }
    let still = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    with_vehicle(spec, still, Columns)
}

/// The integrator named `name` (`exact` or `rk45`), with the tolerances checked where they
/// apply (`rtol` in [2.2e-14, 1), `atol` >= 0).
pub fn method(name: &str, rtol: f64, atol: f64) -> Result<Method> {
    match name {
        "exact" => Ok(Method::Exact),
        "rk45" => {
            check(
                "rtol",
                rtol,
                MIN_RTOL,
                true,
                1.0 - f64::EPSILON,
                "must lie in [2.2e-14, 1)",
            )?;
            check("atol", atol, 0.0, true, 1e300, "must be finite and >= 0")?;
            Ok(Method::Rk45 { rtol, atol })
        }
        _ => Err(Error::InvalidOption {
            name: "method",
            value: clip(name),
            why: "the integrator is exact or rk45",
        }),
    }
}
