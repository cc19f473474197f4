//! The seed paper's own study, apart from the engine: the quarter car's Laplace route
//! ([`laplace`]: Delta(s), Table 1, the inverse transforms of Eqs. 6–11) and the reproduction
//! of its results ([`reproduce`]: Table 1, Figures 3–13, the sweep and `summary.md`).
//!
//! The paper is one user of the framework: this module uses the model, solver and analysis
//! layers, and nothing below it uses this module.

pub mod compare;
#[cfg(feature = "plot")]
pub mod compare_figures;
mod files;
pub mod laplace;
mod linear;
mod quarter_car;
#[cfg(feature = "plot")]
pub mod reproduce;
mod stats;
mod steady;
mod sweep;

pub use files::{
    COLUMNS, PAPER_SWEEP_QUANTITIES, paper_sweep_columns, paper_sweep_header, write_sweep,
};
pub use linear::{LinearResponse, eq15_mean, eq15_slope, linear_response};
pub use quarter_car::{DamperMode, QuarterCar, characteristic_roots, quartic_roots};
pub use stats::{PeriodStats, Quantity};
pub use steady::{SteadyState, SteadyStateOptions, run, steady_state};
pub use sweep::{Fig13, LineFit, SweepOptions, SweepPoint, fig13, sweep};
