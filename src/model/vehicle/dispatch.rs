//! From a model whose size is known only at run time to code generic over the state
//! dimension: [`with_vehicle`] assembles a spec, picks the [`Vehicle`] of its dimension and
//! runs an [`OnVehicle`] job on it. It is the one place that lists the dimensions.

use super::*;

// The match in `with_vehicle` lists every dimension up to MAX_DOF.
const _: () = assert!(MAX_DOF == 8);

/// A computation on a vehicle of any state dimension, run by [`with_vehicle`].
///
/// `N` is the vehicle's state dimension (twice its degrees of freedom, 2 to 2 x
/// [`MAX_DOF`]); `W` is `N + 8`, the dimension of the vehicle with the eight states of the
/// ISO 2631-1 weighting filters appended (what
/// [`ride`](crate::analysis::ride::ride) integrates).
pub trait OnVehicle {
    /// What the job returns.
    type Output;
    /// Run on `car`.
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> Result<Self::Output>;
}

/// Assemble `spec` for `road` ([`assemble`](fn@assemble)) and run `job` on the vehicle of its state
/// dimension; an error of the assembly (naming the field) or of the job.
///
/// ```
/// use jounce::model::Labelled;
/// use jounce::model::declared::Declared;
/// use jounce::model::vehicle::{presets, with_vehicle, HarmonicRoad, OnVehicle, Vehicle};
///
/// struct States;
/// impl OnVehicle for States {
///     type Output = usize;
///     fn run<const N: usize, const W: usize>(
///         self,
///         car: Declared<Vehicle<N>, N>,
///     ) -> jounce::Result<usize> {
///         Ok(car.state_names().len())
///     }
/// }
///
/// let spec = presets::preset("half-car")?;
/// let road = HarmonicRoad { amplitude: 0.01, freq_hz: 1.5 };
/// assert_eq!(with_vehicle(&spec, road, States)?, 8);
/// # Ok::<(), jounce::Error>(())
/// ```
pub fn with_vehicle<J: OnVehicle>(
    spec: &VehicleSpec,
    road: impl Into<Road>,
    job: J,
) -> Result<J::Output> {
    fn go<J: OnVehicle, const N: usize, const W: usize>(
        assembly: Assembly,
        job: J,
    ) -> Result<J::Output> {
        job.run::<N, W>(Declared::new(Vehicle::<N>::from_assembly(assembly)?)?)
    }
    let assembly = assemble(spec, road)?;
    match assembly.dof() {
        1 => go::<J, 2, 10>(assembly, job),
        2 => go::<J, 4, 12>(assembly, job),
        3 => go::<J, 6, 14>(assembly, job),
        4 => go::<J, 8, 16>(assembly, job),
        5 => go::<J, 10, 18>(assembly, job),
        6 => go::<J, 12, 20>(assembly, job),
        7 => go::<J, 14, 22>(assembly, job),
        8 => go::<J, 16, 24>(assembly, job),
        // `assemble` refuses more than MAX_DOF degrees of freedom already.
        n => Err(super::assemble::too_many_dof(n)),
    }
}
