//! The argument groups the commands share: where a command writes, which model it runs,
//! which integrator.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use jounce::Error;
use jounce::error::clip;
use jounce::integrators::Method;
use jounce::model::{QuarterCarParams, load_params};
use jounce::study::ModelSource;

/// Where a command writes.
#[derive(Args, Debug, Clone)]
pub struct OutArgs {
    /// Output folder. Written whole or not at all (through a temporary folder beside it); an
    /// existing non-empty folder is refused unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace an existing output folder.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct CarArgs {
    /// Built-in model: paper (reproduces the paper's results), paper-as-printed,
    /// quarter-car-stops, half-car, full-car, half-car-seat, quarter-car-friction,
    /// quarter-car-skyhook or quarter-car-skyhook-100hz (see `jounce preset --list`).
    #[arg(
        long,
        value_name = "NAME",
        default_value = "paper",
        conflicts_with_all = ["config", "model"]
    )]
    pub(crate) preset: String,
    /// Quarter-car parameter file (TOML, or JSON by a .json extension) with m1, m2, c1, k1,
    /// k2, c2_compression, c2_rebound (`jounce preset paper --params` prints one).
    #[arg(long, value_name = "FILE", conflicts_with = "model")]
    pub(crate) config: Option<PathBuf>,
    /// Model file (TOML, or JSON by a .json extension): bodies, elements, tracks
    /// (`jounce preset NAME` prints one).
    #[arg(long, value_name = "FILE")]
    pub(crate) model: Option<PathBuf>,
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MethodName {
    /// The exact Laplace-interval integrator.
    Exact,
    /// Dormand-Prince 5(4) with event location.
    Rk45,
}

#[derive(Args, Debug, Clone, Copy)]
pub(crate) struct MethodArgs {
    /// Integrator.
    #[arg(long, value_enum, default_value_t = MethodName::Exact)]
    pub(crate) method: MethodName,
    /// Relative tolerance (rk45).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "R",
        default_value_t = 1e-10
    )]
    pub(crate) rtol: f64,
    /// Absolute tolerance (rk45).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "A",
        default_value_t = 1e-12
    )]
    pub(crate) atol: f64,
}

impl MethodArgs {
    pub(crate) fn method(&self) -> Result<Method, Error> {
        let name = match self.method {
            MethodName::Exact => "exact",
            MethodName::Rk45 => "rk45",
        };
        jounce::study::method(name, self.rtol, self.atol)
    }
}

impl CarArgs {
    pub(crate) fn car(&self) -> Result<ModelSource, Error> {
        if let Some(path) = &self.model {
            return ModelSource::load(path);
        }
        if let Some(path) = &self.config {
            return ModelSource::load_params(path);
        }
        ModelSource::preset(&self.preset)
    }

    /// The paper's car's parameters, for `reproduce` (the paper's own study): a parameter
    /// preset (`paper`, `paper-as-printed`) or a parameter file.
    pub(crate) fn params(&self) -> Result<QuarterCarParams, Error> {
        let not_paper = |field: &str, name: &str| Error::InvalidModel {
            field: field.into(),
            why: format!(
                "`{}`: `reproduce` runs on the paper's quarter car only (--preset paper|paper-as-printed or --config); `simulate`, `modes`, `steady`, `sweep` and `ride` take any model",
                clip(name)
            ),
        };
        if let Some(path) = &self.model {
            return Err(not_paper("--model", &path.display().to_string()));
        }
        let params = match &self.config {
            Some(path) => load_params(path)?,
            None => {
                QuarterCarParams::preset(&self.preset).map_err(|_| {
                    match ModelSource::preset(&self.preset) {
                        Ok(_) => not_paper("--preset", &self.preset),
                        Err(e) => e,
                    }
                })?
            }
        };
        params.validate()?;
        Ok(params)
    }
}
