//! Model fields addressed by path: by index as in the model file (`elements[1].slopes[2]`)
//! or by the name of a body, element or track (`damper.slopes[2]`, `body.mass`, `front.x`),
//! read for their unit and written with a new value, the edited model checked again. Sweeps
//! (`--param`) and ride studies (`--grid`) name their fields this way.

use crate::error::clip;
use crate::model::vehicle::VehicleSpec;
use crate::{Error, Result};

/// Top-level fields of a model description (a path starting with one of these is taken as
/// it stands; any other first name is looked up among the bodies, elements and tracks).
const TOP_FIELDS: [&str; 7] = [
    "name",
    "description",
    "gravity",
    "speed",
    "bodies",
    "tracks",
    "elements",
];

/// `path` with a leading body, element or track name (`damper.slopes[2]`, `body.mass`,
/// `front.x`) written as its index path (`elements[1].slopes[2]`); index paths and top-level
/// fields are returned as they are. `option` names the flag in errors.
pub fn index_path(spec: &VehicleSpec, path: &str, option: &'static str) -> Result<String> {
    let head_len = path.find(['.', '[']).unwrap_or(path.len());
    let (head, rest) = path.split_at(head_len);
    if TOP_FIELDS.contains(&head) {
        return Ok(path.to_string());
    }
    let bad = |why: &'static str| Error::InvalidOption {
        name: option,
        value: clip(path),
        why,
    };
    if !rest.starts_with('.') {
        return Err(bad(
            "expected a field of the model: NAME.FIELD (a body, element or track by name: damper.slopes[0], body.mass) or its index path (elements[1].stiffness, bodies[0].mass, gravity)",
        ));
    }
    let mut found = Vec::new();
    let lists: [(&str, Vec<&str>); 3] = [
        (
            "bodies",
            spec.bodies.iter().map(|b| b.name.as_str()).collect(),
        ),
        (
            "elements",
            spec.elements.iter().map(|e| e.name.as_str()).collect(),
        ),
        (
            "tracks",
            spec.tracks.iter().map(|t| t.name.as_str()).collect(),
        ),
    ];
    for (list, names) in &lists {
        for (i, n) in names.iter().enumerate() {
            if *n == head {
                found.push(format!("{list}[{i}]{rest}"));
            }
        }
    }
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(bad(
            "the model has no body, element or track of this name (see `jounce preset NAME` or the model file for the names)",
        )),
        _ => Err(bad(
            "this name is both a body's and an element's or a track's; give the index path (elements[1].stiffness, bodies[0].mass)",
        )),
    }
}

/// The unit of a model field by its last name (`front_damper.slopes[0]`: N s/m), as the
/// model file takes it; `-` for a name without one.
pub fn field_unit(path: &str) -> &'static str {
    let last = path.rsplit('.').next().unwrap_or(path);
    let key = last.split('[').next().unwrap_or(last);
    match key {
        "mass" => "kg",
        "pitch_inertia" | "roll_inertia" => "kg m^2",
        "stiffness" => "N/m",
        "damping" | "slopes" | "c_on" | "c_off" => "N s/m",
        "breakpoints" => "m/s",
        "force" | "static_force" => "N",
        "sample_hz" => "Hz",
        "clearance" | "x" | "y" | "points" => "m",
        "gravity" => "m/s^2",
        "speed" => "m/s",
        "amplitude" => "m",
        _ => "-",
    }
}

/// Set the number at `path` (`elements[1].stiffness`, or by name `damper.slopes[2]`,
/// `body.mass`) in a model description; errors name `--param`.
pub fn set_param(spec: &VehicleSpec, path: &str, value: f64) -> Result<VehicleSpec> {
    set_field(spec, path, value, "param")
}

/// [`set_param`] with errors naming `option` (`grid` for a study).
pub fn set_field(
    spec: &VehicleSpec,
    path: &str,
    value: f64,
    option: &'static str,
) -> Result<VehicleSpec> {
    let edited = edit_field(spec, path, value, option)?;
    check_edited(&edited, &[(path, value)])?;
    Ok(edited)
}

/// The model with `value` written into the field at `path` (errors name `option`), not yet
/// checked as a model: [`check_edited`] checks it once all edits are made, and a run's
/// assembly checks it anyway.
pub fn edit_field(
    spec: &VehicleSpec,
    path: &str,
    value: f64,
    option: &'static str,
) -> Result<VehicleSpec> {
    let bad = |why: &'static str| Error::InvalidOption {
        name: option,
        value: clip(path),
        why,
    };
    let resolved = index_path(spec, path, option)?;
    let mut root = serde_json::to_value(spec).map_err(|_| bad("the model cannot be edited"))?;
    let mut node = &mut root;
    let parts: Vec<&str> = resolved.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((key, rest)) => (
                key,
                Some(
                    rest.trim_end_matches(']')
                        .parse::<usize>()
                        .map_err(|_| bad("an index must be a number: name[3]"))?,
                ),
            ),
            None => (*part, None),
        };
        let last = k + 1 == parts.len() && index.is_none();
        let obj = node
            .as_object_mut()
            .ok_or_else(|| bad("no such field in the model"))?;
        if last {
            // a missing optional field (a damping left out) may be given
            obj.insert(key.to_string(), serde_json::json!(value));
            break;
        }
        node = obj
            .get_mut(key)
            .ok_or_else(|| bad("no such field in the model"))?;
        if let Some(i) = index {
            node = node.get_mut(i).ok_or_else(|| bad("index out of range"))?;
            if k + 1 == parts.len() {
                if !node.is_number() {
                    return Err(bad("not a number"));
                }
                *node = serde_json::json!(value);
            }
        }
    }
    let edited: VehicleSpec = serde_json::from_value(root).map_err(|_| {
        bad("no such numeric field in the model (see `jounce preset NAME` for the names)")
    })?;
    Ok(edited)
}

/// Check a model made by [`edit_field`]: an error names the edits (`path = value, ...`) and
/// says what the model's check found.
pub fn check_edited(edited: &VehicleSpec, edits: &[(&str, f64)]) -> Result<()> {
    crate::model::vehicle::file::check(edited).map_err(|e| Error::InvalidModel {
        field: edits
            .iter()
            .map(|(path, value)| format!("{} = {value}", clip(path)))
            .collect::<Vec<_>>()
            .join(", "),
        why: e.to_string(),
    })
}
