//! How a model describes itself to the writers: names and units of its states and outputs,
//! and names of its modes and events.

use super::{HybridSystem, State};

/// What a model tells the generic writers ([`SystemCsv`](crate::io::SystemCsv)) about itself: names and units of
/// its states and outputs, the outputs' values, and names for modes and events.
pub trait Labelled<const N: usize>: HybridSystem<N> {
    /// Names of the state components (column names).
    fn state_names(&self) -> Vec<String>;
    /// Units of the state components.
    fn state_units(&self) -> Vec<String>;
    /// Names of further outputs (element forces, road heights); default none.
    fn output_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// `(unit, meaning)` of each output.
    fn output_docs(&self) -> Vec<(String, String)> {
        Vec::new()
    }
    /// The outputs at `(t, x)` in `mode`, appended to `out`.
    fn outputs(&self, _mode: Self::Mode, _t: f64, _x: &State<N>, _out: &mut Vec<f64>) {}
    /// A name of `mode` for files (no commas, quotes or newlines).
    fn mode_name(&self, mode: Self::Mode) -> String {
        format!("{mode:?}").replace([',', '"', '\n'], " ")
    }
    /// What crossed at an event (its `guards`), and the regime before and after, for
    /// `events.csv`.
    fn event_names(
        &self,
        guards: &[usize],
        before: Self::Mode,
        after: Self::Mode,
    ) -> (String, String, String) {
        let what: Vec<String> = guards.iter().map(|&g| self.guard_name(g)).collect();
        (
            what.join("+"),
            self.mode_name(before),
            self.mode_name(after),
        )
    }
}
