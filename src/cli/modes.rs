//! `jounce modes`: the modes of vibration of a model in the regimes asked for.

use jounce::Error;
use jounce::analysis::modes::ModeKind;

use super::CarArgs;

/// Print the modes of `car` in the regimes `regime` selects (a table, or JSON).
pub(crate) fn run(car: &CarArgs, regime: &str, json: bool) -> Result<(), Error> {
    let report = jounce::study::modes::modes(&car.car()?, regime)?;
    if json {
        let text = serde_json::to_string(&report).map_err(|e| Error::InvalidOption {
            name: "--json",
            value: e.to_string(),
            why: "the report could not be written as JSON",
        })?;
        return say!("{text}");
    }
    let width = (report.regimes.iter())
        .flat_map(|r| r.modes.iter().map(|m| m.label.len()))
        .fold(6, usize::max);
    for r in &report.regimes {
        say!(
            "regime: {}{}",
            r.regime,
            if r.nominal { " (at rest)" } else { "" }
        )?;
        say!(
            "  {:<12} {:>10} {:>10} {:>8}  {:<width$}  shape: dof amplitude@phase_deg (energy share)",
            "kind",
            "f_d [Hz]",
            "f_n [Hz]",
            "zeta",
            "motion"
        )?;
        for m in &r.modes {
            let zeta = m
                .damping_ratio
                .map_or_else(|| "-".to_string(), |z| format!("{z:.4}"));
            let shape: Vec<String> = m
                .shape
                .iter()
                .filter(|s| s.energy >= 1e-4 || m.kind == ModeKind::Rigid)
                .map(|s| {
                    // (+ 0.0: no "-0" for a phase that rounds to zero from below)
                    let phase = s.phase_deg.round() + 0.0;
                    format!("{} {:.3}@{phase} ({:.2})", s.dof, s.amplitude, s.energy)
                })
                .collect();
            say!(
                "  {:<12} {:>10.4} {:>10.4} {:>8}  {:<width$}  {}",
                m.kind.name(),
                m.damped_hz,
                m.undamped_hz,
                zeta,
                m.label,
                shape.join(", ")
            )?;
        }
    }
    if report.regime_count > report.regimes.len() {
        say!(
            "({} of {} regimes shown; choose some with --regime ELEMENT=REGIME,...)",
            report.regimes.len(),
            report.regime_count
        )?;
    }
    Ok(())
}
