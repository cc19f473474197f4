//! Analyses of any model: [`periodic`] (periodic orbits with saltation matrices and Floquet
//! multipliers), [`modes`] (modes and natural frequencies per regime), [`ride`] (ISO 2631-1
//! ride metrics on a road) and [`weighting`] (the ISO 2631-1 frequency weightings).

pub mod modes;
pub mod periodic;
pub mod ride;
pub mod weighting;
