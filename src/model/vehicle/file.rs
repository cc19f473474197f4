//! Model files: a [`VehicleSpec`] as TOML, or JSON by a `.json` extension; loading
//! ([`load_model`], size-capped), parsing ([`parse_model`]), checking ([`check`]: the model is
//! assembled once), the line of a field in a TOML text ([`locate`]) and writing ([`to_toml`]).
//!
//! ```toml
//! name = "my-quarter-car"
//! bodies = [{ name = "body", mass = 400.0 }, { name = "wheel", mass = 45.0 }]
//! tracks = [{ name = "road" }]
//! elements = [
//!     { name = "spring", type = "spring", top = "body", bottom = "wheel", stiffness = 22000.0 },
//!     { name = "tyre", type = "tyre", top = "wheel", road = "road", stiffness = 190000.0 },
//! ]
//! ```
//!
//! Every element and field, with units and defaults: `docs/model-file.md`. Errors name the
//! field (`elements[1].stiffness`) and, in TOML, the line.

use std::path::Path;

use super::{HarmonicRoad, TableSpec, VehicleSpec};
use crate::error::{Error, Result};
use crate::error::{one_line, toml_message};

/// Largest model file read \[bytes\].
pub const MAX_MODEL_BYTES: u64 = 1 << 20;

/// Read, parse and check a model file. Errors name the file, the field and (TOML) the line.
pub fn load_model(path: &Path) -> Result<VehicleSpec> {
    let err = |why: String| Error::Config {
        path: path.to_path_buf(),
        why,
    };
    let text = crate::files::read_text(path, MAX_MODEL_BYTES).map_err(err)?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let base = path.parent().unwrap_or(Path::new(""));
    parse_model_in(&text, json, Some(base)).map_err(err)
}

/// Parse and check a model given as text (TOML, or JSON when `json`); the error message names
/// the field and, in TOML, the line. A damper's `table` must be rows here (a table file is
/// read by [`load_model`], relative to the model file).
pub fn parse_model(text: &str, json: bool) -> std::result::Result<VehicleSpec, String> {
    parse_model_in(text, json, None)
}

/// [`parse_model`], with the damper tables given as files read from the folder `base`.
fn parse_model_in(
    text: &str,
    json: bool,
    base: Option<&Path>,
) -> std::result::Result<VehicleSpec, String> {
    let mut spec: VehicleSpec = if json {
        serde_json::from_str(text).map_err(|e| one_line(&e.to_string()))?
    } else {
        toml::from_str(text).map_err(|e| toml_message(text, &e))?
    };
    if let Some(base) = base {
        read_tables(&mut spec, base).map_err(|(field, why)| {
            let at = if json {
                String::new()
            } else {
                locate(text, &field).map_or(String::new(), |l| format!(" (line {l})"))
            };
            format!("`{field}`{at}: {why}")
        })?;
    }
    match check(&spec) {
        Ok(()) => Ok(spec),
        Err(Error::InvalidModel { field, why }) => {
            let at = if json {
                String::new()
            } else {
                locate(text, &field).map_or(String::new(), |l| format!(" (line {l})"))
            };
            Err(format!("`{field}`{at}: {why}"))
        }
        Err(e) => Err(e.to_string()),
    }
}

/// Largest damper table file read \[bytes\].
pub const MAX_TABLE_BYTES: u64 = 1 << 20;

/// Every damper `table` given as a file name replaced by the file's rows (the path relative
/// to `base`); an error is `(field, why)`, the why naming the file and its line.
fn read_tables(spec: &mut VehicleSpec, base: &Path) -> std::result::Result<(), (String, String)> {
    for (i, e) in spec.elements.iter_mut().enumerate() {
        let Some(TableSpec::File(name)) = &e.table else {
            continue;
        };
        let field = format!("elements[{i}].table");
        let path = base.join(name);
        let shown = crate::error::clip(name);
        let text = crate::files::read_text(&path, MAX_TABLE_BYTES)
            .map_err(|why| (field.clone(), format!("`{shown}`: {why}")))?;
        let rows = table_rows(&text).map_err(|why| (field.clone(), format!("`{shown}` {why}")))?;
        e.table = Some(TableSpec::Rows(rows));
    }
    Ok(())
}

/// The rows `[velocity, force]` of a table file's text: two numbers a line (more fields are
/// an error), a first line of names skipped, lines starting with `#` skipped.
fn table_rows(text: &str) -> std::result::Result<Vec<[f64; 2]>, String> {
    let mut reader = crate::files::number_table(text);
    let mut rows = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record = record.map_err(|e| one_line(&e.to_string()))?;
        let line = record.position().map_or(k as u64 + 1, csv::Position::line);
        let numbers: Vec<Option<f64>> = record.iter().map(|f| f.parse::<f64>().ok()).collect();
        if k == 0 && numbers.iter().any(Option::is_none) {
            continue; // a header
        }
        match numbers.as_slice() {
            [Some(v), Some(f)] => rows.push([*v, *f]),
            _ => {
                return Err(format!(
                    "line {line}: `{}` is not two numbers (velocity m/s, force N)",
                    crate::error::clip(&record.iter().collect::<Vec<_>>().join(","))
                ));
            }
        }
    }
    Ok(rows)
}

/// Check a description completely (every field, the static equilibrium), as assembly does.
pub fn check(spec: &VehicleSpec) -> Result<()> {
    let road = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    super::assemble(spec, road).map(drop)
}

/// The 1-based line of `field` (`elements[2].stiffness`, `bodies[0]`) in a TOML text laid out
/// with `[[array]]` headers, if it can be found.
pub fn locate(text: &str, field: &str) -> Option<usize> {
    let (head, rest) = field.split_once('.').unwrap_or((field, ""));
    let (array, index) = match head.split_once('[') {
        Some((a, i)) => (a, i.trim_end_matches(']').parse::<usize>().ok()?),
        None => {
            // a top-level key
            return text
                .lines()
                .position(|l| key_of(l) == Some(head))
                .map(|i| i + 1);
        }
    };
    let header = format!("[[{array}]]");
    let mut seen = 0;
    let mut start = None;
    for (i, line) in text.lines().enumerate() {
        if line.trim() == header {
            if seen == index {
                start = Some(i);
                break;
            }
            seen += 1;
        }
    }
    let start = start?;
    let key = rest.split(['.', '[']).next().unwrap_or("");
    if key.is_empty() {
        return Some(start + 1);
    }
    for (i, line) in text.lines().enumerate().skip(start + 1) {
        if line.trim_start().starts_with('[') {
            break;
        }
        if key_of(line) == Some(key) {
            return Some(i + 1);
        }
    }
    Some(start + 1)
}

fn key_of(line: &str) -> Option<&str> {
    let (k, _) = line.split_once('=')?;
    Some(k.trim().trim_matches('"'))
}

/// A model as a TOML file, with a header comment naming the units.
pub fn to_toml(spec: &VehicleSpec) -> Result<String> {
    let body = toml::to_string(spec).map_err(|e| Error::InvalidModel {
        field: "model".into(),
        why: e.to_string(),
    })?;
    Ok(format!(
        "# jounce model `{}`: {}\n\
         # Units: SI (m, kg, kg m^2, N, N/m, N s/m, m/s, Hz, rad). Displacements from static\n\
         # equilibrium, upwards positive; points [x, y] from the body's reference point, x forward,\n\
         # y to the left. Element types: spring, damper, bump-stop, rebound-stop, tyre,\n\
         # anti-roll-bar, seat, friction, skyhook, groundhook.\n\
         # Run with: jounce simulate --model FILE --freq-hz F --amplitude A ...\n\n{body}",
        spec.name, spec.description
    ))
}
