//! The description of a vehicle, as model files hold it.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Standard gravity \[m/s²\], the default of [`VehicleSpec::gravity`].
pub const STANDARD_GRAVITY: f64 = 9.81;

fn default_gravity() -> f64 {
    STANDARD_GRAVITY
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// A vehicle: rigid bodies, the elements between them, and the road tracks under it.
///
/// Coordinates are displacements from the static equilibrium (upwards positive), pitch
/// positive when the front rises, roll positive when the left side rises. A point at `[x, y]`
/// on a body (`x` forward, `y` to the left, from the body's reference point, in m) moves by
/// `z + x pitch + y roll` (small angles).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// The model's name.
    pub name: String,
    /// A line of description.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Gravitational acceleration \[m/s²\] (0: none; it only matters where a tyre can lift
    /// off, as the static loads it sets are then released).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// Forward speed \[m/s\]: a track at `x` sees the road `(x_front - x) / speed` later than
    /// the front-most track. Needed when tracks lie at different `x`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// The bodies (each one to three degrees of freedom).
    pub bodies: Vec<BodySpec>,
    /// The road tracks that elements stand on (none: no road input).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tracks: Vec<TrackSpec>,
    /// The elements.
    pub elements: Vec<ElementSpec>,
}

/// A rigid body. It heaves; it pitches if it has a `pitch_inertia` and rolls if it has a
/// `roll_inertia`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Name (states are `<name>.z`, `<name>.pitch`, `<name>.roll` and their rates).
    pub name: String,
    /// Mass \[kg\].
    pub mass: f64,
    /// Pitch moment of inertia about the reference point \[kg m²\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_inertia: Option<f64>,
    /// Roll moment of inertia about the reference point \[kg m²\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll_inertia: Option<f64>,
    /// Named attachment points `[x, y]` \[m\] (referred to as `<body>.<point>`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub points: BTreeMap<String, [f64; 2]>,
}

/// A road track: the surface under one line of wheels, `A sin(2 pi f (t - delay) + phase)`
/// for the run's amplitude `A` and frequency `f`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSpec {
    /// Name (elements refer to it by `road = "<name>"`).
    pub name: String,
    /// Longitudinal position of the contact \[m\] (sets the delay with `speed`).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub x: f64,
    /// Phase of the harmonic input \[rad\].
    #[serde(default, skip_serializing_if = "is_zero")]
    pub phase: f64,
}

/// The kinds of element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ElementKind {
    /// A linear spring: `stiffness`.
    Spring,
    /// A damper: linear (`damping`), piecewise-linear in velocity (`slopes`, `breakpoints`),
    /// or through measured points (`table`).
    Damper,
    /// A bump stop: engages beyond `clearance` of compression from static (`stiffness`,
    /// optional `damping`), or progressive in `stages`.
    BumpStop,
    /// A rebound stop: engages beyond `clearance` of extension from static.
    ReboundStop,
    /// A tyre: `stiffness`, optional `damping`; `lift_off` (default true) lets it leave the
    /// road.
    Tyre,
    /// An anti-roll bar: a spring (`stiffness`) on the difference of the deflections of the
    /// elements `left` and `right`.
    AntiRollBar,
    /// A seat: a mass (`mass`, the occupant and the cushion frame) on a cushion (`stiffness`,
    /// `damping`) standing on the point `bottom`; the mass is a body of the seat's name.
    Seat,
    /// Coulomb friction between two body points (`top`, `bottom`): a force of `force` against
    /// the relative motion while they slide, and sticking (the points moving together) while
    /// the force that holds them lies within `static_force` (default `force`).
    Friction,
    /// An on–off skyhook damper between two body points (`top`, the body, and `bottom`):
    /// damping `c_on` while the absolute vertical velocity of `top` and the extension rate
    /// have the same sign, `c_off` otherwise; on the surface where `top` is still and the
    /// damper can hold it there (the force needed lies between the two), it holds it.
    Skyhook,
    /// An on–off groundhook damper between two body points (`top` and `bottom`, the wheel):
    /// damping `c_on` while the absolute vertical velocity of `bottom` and the extension rate
    /// have opposite signs, `c_off` otherwise; it holds `bottom` still as the skyhook holds
    /// its `top`.
    Groundhook,
}

impl ElementKind {
    /// Every kind, in the order the model-file reference gives them.
    pub const ALL: [ElementKind; 10] = [
        ElementKind::Spring,
        ElementKind::Damper,
        ElementKind::BumpStop,
        ElementKind::ReboundStop,
        ElementKind::Tyre,
        ElementKind::AntiRollBar,
        ElementKind::Seat,
        ElementKind::Friction,
        ElementKind::Skyhook,
        ElementKind::Groundhook,
    ];

    /// The fields an element of this kind takes besides `name` and `type` (any other is
    /// refused by name).
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            ElementKind::Spring => &["top", "bottom", "road", "stiffness"],
            ElementKind::Damper => &[
                "top",
                "bottom",
                "road",
                "damping",
                "slopes",
                "breakpoints",
                "table",
            ],
            ElementKind::BumpStop | ElementKind::ReboundStop => &[
                "top",
                "bottom",
                "road",
                "stiffness",
                "damping",
                "clearance",
                "stages",
            ],
            ElementKind::Tyre => &["top", "bottom", "road", "stiffness", "damping", "lift_off"],
            ElementKind::AntiRollBar => &["left", "right", "stiffness"],
            ElementKind::Seat => &["bottom", "mass", "stiffness", "damping"],
            ElementKind::Friction => &["top", "bottom", "force", "static_force"],
            ElementKind::Skyhook | ElementKind::Groundhook => {
                &["top", "bottom", "c_on", "c_off", "sample_hz"]
            }
        }
    }

    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Spring => "spring",
            ElementKind::Damper => "damper",
            ElementKind::BumpStop => "bump-stop",
            ElementKind::ReboundStop => "rebound-stop",
            ElementKind::Tyre => "tyre",
            ElementKind::AntiRollBar => "anti-roll-bar",
            ElementKind::Seat => "seat",
            ElementKind::Friction => "friction",
            ElementKind::Skyhook => "skyhook",
            ElementKind::Groundhook => "groundhook",
        }
    }
}

/// An element between two points (`top` and `bottom`; `bottom` absent: the ground, or the
/// road track `road`). Its deflection is `u(top) - u(bottom)`, positive in extension; its
/// force is positive in tension (a damper's is positive in extension, a tyre's is negative
/// while it carries load).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementSpec {
    /// Name (the force column is `<name>.force`).
    pub name: String,
    /// Kind.
    #[serde(rename = "type")]
    pub kind: ElementKind,
    /// Upper end: `<body>` (its reference point) or `<body>.<point>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top: Option<String>,
    /// Lower end: `<body>` or `<body>.<point>` (absent: the ground or the road).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bottom: Option<String>,
    /// The road track under the lower end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub road: Option<String>,
    /// Anti-roll bar: the left element.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left: Option<String>,
    /// Anti-roll bar: the right element.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right: Option<String>,
    /// Seat: the seated mass \[kg\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Stiffness \[N/m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Damping \[N s/m\] (a linear damper, a stop's or a tyre's damping).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// Piecewise-linear damper: the slopes \[N s/m\], lowest velocity first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slopes: Option<Vec<f64>>,
    /// Piecewise-linear damper: the velocities between the slopes \[m/s\], increasing (one
    /// fewer than the slopes). The force is continuous and zero at zero velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breakpoints: Option<Vec<f64>>,
    /// Damper: measured points `[velocity m/s, force N]`, velocity increasing; the force is
    /// straight between them, extended with the end slopes, and zero at zero velocity. In a
    /// model file also the name of a CSV file of them, read when the file is loaded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TableSpec>,
    /// Stop clearance from the static position \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<f64>,
    /// Progressive stop: its stages `[travel m, stiffness N/m]`, travel from the static
    /// position increasing: from each stage's travel on the stop's stiffness is that stage's
    /// (the force continuous), in place of `clearance` and `stiffness`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stages: Option<Vec<[f64; 2]>>,
    /// Tyre: whether it may leave the road (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_off: Option<bool>,
    /// Friction: the sliding (kinetic) force \[N\], against the relative velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<f64>,
    /// Friction: the largest force that holds the points together while they stick \[N\]
    /// (at least `force`; default `force`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub static_force: Option<f64>,
    /// Skyhook, groundhook: the damping while the controller has it on \[N s/m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_on: Option<f64>,
    /// Skyhook, groundhook: the damping while the controller has it off \[N s/m\] (at most
    /// `c_on`; default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_off: Option<f64>,
    /// Skyhook, groundhook: a sampled controller's rate \[Hz\]: the setting is decided from
    /// the state at each sample `k / sample_hz` and held until the next (absent: continuous
    /// in time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_hz: Option<f64>,
}

/// A damper's measured points: the rows, or (in a model file) a CSV file holding them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TableSpec {
    /// `[[velocity, force], ...]` \[m/s, N\].
    Rows(Vec<[f64; 2]>),
    /// A CSV file of velocity \[m/s\] and force \[N\] (a first line of names, lines
    /// starting with `#` skipped), relative to the model file; [`load_model`](super::file::load_model)
    /// replaces it by its rows.
    File(String),
}

impl ElementSpec {
    /// An element of `kind` named `name` with every optional field absent.
    pub fn new(name: &str, kind: ElementKind) -> Self {
        ElementSpec {
            name: name.into(),
            kind,
            top: None,
            bottom: None,
            road: None,
            left: None,
            right: None,
            mass: None,
            stiffness: None,
            damping: None,
            slopes: None,
            breakpoints: None,
            table: None,
            clearance: None,
            stages: None,
            lift_off: None,
            force: None,
            static_force: None,
            c_on: None,
            c_off: None,
            sample_hz: None,
        }
    }
    /// Between `top` and `bottom` (`None`: the ground).
    pub fn between(mut self, top: &str, bottom: Option<&str>) -> Self {
        self.top = Some(top.into());
        self.bottom = bottom.map(Into::into);
        self
    }
    /// On the road track `track`.
    pub fn on_road(mut self, track: &str) -> Self {
        self.road = Some(track.into());
        self
    }
    /// With stiffness \[N/m\].
    pub fn stiffness(mut self, k: f64) -> Self {
        self.stiffness = Some(k);
        self
    }
    /// With damping \[N s/m\].
    pub fn damping(mut self, c: f64) -> Self {
        self.damping = Some(c);
        self
    }
}
