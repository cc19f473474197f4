//! The modes job (`jounce modes`, `jounce.modes`): the modes of vibration of a model in the
//! regimes asked for.

use crate::analysis::modes::{RegimeModes, Regimes, vehicle_modes};
use crate::error::Result;
use crate::model::Declared;
use crate::model::vehicle::{HarmonicRoad, OnVehicle, Vehicle, with_vehicle};
use crate::study::ModelSource;

/// The modes of a model, as both front ends report them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModesReport {
    /// The model's name.
    pub model: String,
    /// The regimes analysed, each with its modes (the regime at rest first where it is one).
    pub regimes: Vec<RegimeModes>,
    /// How many regimes the selection holds (more than listed when above
    /// [`MAX_REGIMES`](crate::analysis::modes::MAX_REGIMES)).
    pub regime_count: usize,
}

/// [`vehicle_modes`] in the regimes it holds.
struct Modes<'a>(&'a Regimes);

impl OnVehicle for Modes<'_> {
    type Output = (Vec<RegimeModes>, usize);
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> Result<Self::Output> {
        vehicle_modes(&car, self.0)
    }
}

/// The modes of `model` in the regimes `regime` names (`rest`, `nominal`, `all` or
/// `ELEMENT=REGIME,...`, see [`Regimes::parse`]); the paper's car as its vehicle preset.
pub fn modes(model: &ModelSource, regime: &str) -> Result<ModesReport> {
    let spec = &model.spec;
    let which = Regimes::parse(regime)?;
    let road = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    let (regimes, regime_count) = with_vehicle(spec, road, Modes(&which))?;
    Ok(ModesReport {
        model: spec.name.clone(),
        regimes,
        regime_count,
    })
}
