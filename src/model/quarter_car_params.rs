//! The parameters of the paper's quarter car (its masses, stiffnesses and the two damping
//! coefficients of the asymmetric damper), their presets and checks, and the parameter file
//! that holds them (`--config`). The `paper` vehicle preset is built from them.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, non_negative, one_line, positive, toml_message};
use crate::files::read_text;

/// Physical parameters of the quarter car. Field names are those of parameter files.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuarterCarParams {
    /// Unsprung mass m1 (axle, wheel, tyre) \[kg\].
    pub m1: f64,
    /// Sprung mass m2 (body share) \[kg\].
    pub m2: f64,
    /// Tyre damping c1 \[N s/m\].
    pub c1: f64,
    /// Tyre stiffness k1 \[N/m\].
    pub k1: f64,
    /// Suspension spring stiffness k2 \[N/m\].
    pub k2: f64,
    /// Suspension damping in compression, the paper's c2(-) \[N s/m\].
    pub c2_compression: f64,
    /// Suspension damping in rebound, the paper's c2(+) \[N s/m\].
    pub c2_rebound: f64,
}

/// Names of the built-in parameter presets, for `--preset`.
pub const PARAM_PRESETS: [&str; 2] = ["paper", "paper-as-printed"];

impl QuarterCarParams {
    /// The values that reproduce the paper's Table 1 and its slope -2(c+ - c-)/k2 = -0.27938 1/Hz:
    /// m1 = 36 kg, m2 = 240 kg, c1 = 50 N s/m, k1 = 160 kN/m, k2 = 16 kN/m, c- = 515 N s/m,
    /// c+ = 2750 N s/m.
    ///
    /// The paper's text prints m1 = 40 kg and k2 = 160 kN/m; with those values the roots of its
    /// Eq. (5) do not match its own Table 1, whereas these reproduce every printed digit. See
    /// [`paper_as_printed`](Self::paper_as_printed) for the printed values.
    pub fn paper() -> Self {
        QuarterCarParams {
            m1: 36.0,
            m2: 240.0,
            c1: 50.0,
            k1: 160e3,
            k2: 16e3,
            c2_compression: 515.0,
            c2_rebound: 2750.0,
        }
    }

    /// The values exactly as printed in the paper's text (m1 = 40 kg, k2 = 160 kN/m). They do
    /// *not* reproduce its Table 1 or figures; kept for comparison.
    pub fn paper_as_printed() -> Self {
        QuarterCarParams {
            m1: 40.0,
            k2: 160e3,
            ..Self::paper()
        }
    }

    /// A preset by name (see [`PARAM_PRESETS`]).
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            "paper-as-printed" => Ok(Self::paper_as_printed()),
            _ => Err(Error::InvalidOption {
                name: "preset",
                value: name.to_string(),
                why: "unknown preset; known presets: paper, paper-as-printed",
            }),
        }
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        positive("m1", self.m1)?;
        positive("m2", self.m2)?;
        non_negative("c1", self.c1)?;
        positive("k1", self.k1)?;
        positive("k2", self.k2)?;
        non_negative("c2_compression", self.c2_compression)?;
        non_negative("c2_rebound", self.c2_rebound)?;
        // Each field may be finite on its own while a ratio in the flow matrix overflows
        // (k1 = 1e300 with m1 = 1e-10): name the ratio rather than fail later in the solver.
        let q = 1.0 / self.m1 + 1.0 / self.m2;
        let ratios = [
            ("k1 / m1", self.k1 / self.m1),
            ("k2 / m1", self.k2 / self.m1),
            ("c1 / m1", self.c1 / self.m1),
            ("c2_compression / m1", self.c2_compression / self.m1),
            ("c2_rebound / m1", self.c2_rebound / self.m1),
            ("k2 (1/m1 + 1/m2)", q * self.k2),
            ("c2_compression (1/m1 + 1/m2)", q * self.c2_compression),
            ("c2_rebound (1/m1 + 1/m2)", q * self.c2_rebound),
        ];
        for (name, value) in ratios {
            if !value.is_finite() {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    why: "this ratio of the parameters overflows; their magnitudes are out of range",
                });
            }
        }
        Ok(())
    }
}

impl Default for QuarterCarParams {
    fn default() -> Self {
        Self::paper()
    }
}

/// Read a parameter file: a regular file of at most 1 MiB (never a device or a FIFO), parsed
/// as TOML, or JSON by a `.json` extension. Errors name the field and the line, and echo at
/// most about 200 characters of the file.
pub fn load_params(path: &Path) -> Result<QuarterCarParams> {
    let err = |why: String| Error::Config {
        path: path.to_path_buf(),
        why,
    };
    let text = read_text(path, MAX_CONFIG_BYTES).map_err(err)?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    parse_params(&text, json).map_err(err)
}

/// Parse quarter-car parameters from TOML (or JSON) text. The message names the field and, for
/// TOML, the line; it quotes at most about 200 characters of the text. The values are not
/// validated here ([`QuarterCarParams::validate`] does that).
pub fn parse_params(text: &str, json: bool) -> std::result::Result<QuarterCarParams, String> {
    let parsed = if json {
        serde_json::from_str::<QuarterCarParams>(text).map_err(|e| e.to_string())
    } else {
        toml::from_str::<QuarterCarParams>(text).map_err(|e| toml_message(text, &e))
    };
    parsed.map_err(|why| one_line(&why))
}

/// Largest parameter file read.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;
