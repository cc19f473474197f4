//! Vehicles assembled from bodies and elements: springs, dampers with piecewise-linear
//! characteristics, bump and rebound stops, tyres that lift off, anti-roll bars.
//!
//! A [`VehicleSpec`] (a Rust value, a preset from [`presets`], or a TOML/JSON model file read
//! by [`mod@file`]) is assembled by [`Vehicle::new`] into a [`Declare`] description; wrapped in
//! [`Declared`] (see [`Vehicle::system`]) it runs under every integrator.
//!
//! **Coordinates.** The state is the generalised displacements from static equilibrium
//! (heave `z` of each body, and its pitch and roll where it has those inertias), then their
//! rates. A point `[x, y]` of a body moves by `z + x pitch + y roll`. Gravity is accounted for
//! exactly: the static loads are those of the linear elastic system under gravity (all
//! elements in their nominal regime: springs, tyres in contact, stops free, dampers at zero
//! velocity), and a regime that drops or adds force (a tyre off the road, a stop engaged)
//! changes the constant forcing by the difference, so that the nominal regime's constant
//! forcing is exactly zero.
//!
//! **Elements and their regimes.** Each element's force (positive in tension; a damper's
//! positive in extension) is affine in its deflection `d` (extension, from static) and
//! deflection rate `v` within a regime:
//!
//! | element | regimes | force | guards |
//! |---|---|---|---|
//! | spring | one | `F0 + k d` | – |
//! | damper (linear) | one | `c v` | – |
//! | damper (slopes `c_0..c_{n-1}`, breakpoints `v_1 < .. < v_{n-1}`) | `n` | `c_r v + f_r`, continuous, `F(0) = 0` | `v - v_i` |
//! | bump stop (clearance `s`) | free, engaged (`d < -s`) | `0`, `k (d + s) + c v` | `d + s` |
//! | rebound stop (clearance `s`) | free, engaged (`d > s`) | `0`, `k (d - s) + c v` | `d - s` |
//! | tyre (static compression `s0`) | contact, airborne (`s0 - d < 0`) | `-k (s0 - d) + c v`, `0` | `s0 - d` |
//! | anti-roll bar | one | `F0 + k (d_left - d_right)` | – |
//!
//! A tyre's deflection includes its road track, so its guard has a time term: the road
//! height. Lift-off is geometric: the tyre leaves the road when its compression reaches zero;
//! with tyre damping the contact force can turn slightly tensile just before that. Likewise a
//! stop with damping can pull briefly as it disengages (its force is `k (d + s) + c v` until
//! `d + s` changes sign). The vehicle's mode is the tuple of its elements' regimes; each element's guards
//! change only its own regime, so crossings of different elements compose, and simultaneous
//! crossings apply every element's transition. A mode's matrices are built on its first use.
//!
//! A regime is entered when its guard crosses zero in its direction (the breakpoints of a
//! damper are half-open: regime `r` holds `v_r <= v < v_{r+1}`); a run that starts on a
//! breakpoint takes the regime its first non-vanishing time derivative points to (see
//! [`declared`](crate::model::declared)).

pub mod file;
pub mod presets;
mod relative;
pub mod road;
pub mod spec;

pub use relative::RELATIVE_STIFFNESS;

use road::TrackInput;
pub use road::{HarmonicRoad, MAX_ROAD_HARMONICS, Road, Surface};

pub use spec::{BodySpec, ElementKind, ElementSpec, STANDARD_GRAVITY, TrackSpec, VehicleSpec};

use nalgebra::{Complex, DMatrix, DVector, SMatrix};

use super::declared::{Declare, Declared, GuardSpec, ModeSpec, Transition};
use super::pwl::{CVector, Coordinates, ExpPolyTerm, Forcing, LinearGuard, TimeFunction};
use super::{Direction, State};
use crate::error::shown_num as num;
use crate::error::{Error, Result};
use crate::model::Ivp;

/// Most degrees of freedom a vehicle may have (states: twice this).
pub const MAX_DOF: usize = 8;

/// Most slopes of a piecewise-linear damper.
pub const MAX_SLOPES: usize = 16;

/// The vehicle's mode: its elements' regimes in one number (mixed radix, see
/// [`Vehicle::regimes`] and [`Vehicle::mode_label`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct VehicleMode(pub u32);

/// `F = k d + c v + f` within a regime.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Law {
    k: f64,
    c: f64,
    f: f64,
}

/// One of an element's guards: `sign * (d or v) + offset`.
#[derive(Debug, Clone)]
struct LocalGuard {
    name: String,
    on_rate: bool,
    sign: f64,
    offset: f64,
}

/// An assembled element.
#[derive(Debug, Clone)]
struct Element {
    name: String,
    kind: ElementKind,
    /// Deflection `d = j . q + sum sigma z_track(t)`.
    j: DVector<f64>,
    road: Vec<(usize, f64)>,
    laws: Vec<Law>,
    regime_names: Vec<String>,
    nominal: usize,
    /// Static force (equilibrium under gravity) \[N\].
    f0: f64,
    guards: Vec<LocalGuard>,
    /// Per regime: (local guard, direction, next regime).
    watch: Vec<Vec<(usize, Direction, usize)>>,
    first_guard: usize,
    stride: u32,
    /// Damper breakpoints, to find the regime of a velocity; stop/tyre threshold otherwise.
    breakpoints: Vec<f64>,
}

impl Element {
    /// The largest stiffness of any of its regimes \[N/m\].
    fn stiffness(&self) -> f64 {
        self.laws.iter().map(|l| l.k.abs()).fold(0.0, f64::max)
    }
}

/// An element's deflection and law as linear forms ([`Vehicle::element_form`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementForm {
    /// The deflection's coefficients over the degrees of freedom.
    pub j: Vec<f64>,
    /// Its road terms: `(track, s)`, the deflection gaining `s` times the track's height.
    pub road: Vec<(usize, f64)>,
    /// Stiffness of the law \[N/m\].
    pub stiffness: f64,
    /// Damping of the law \[N s/m\].
    pub damping: f64,
}

/// A vehicle assembled from a [`VehicleSpec`] for the road input of a run; `N` is the state
/// dimension, twice the degrees of freedom ([`VehicleSpec::state_dim`]).
#[derive(Debug, Clone)]
pub struct Vehicle<const N: usize> {
    spec: VehicleSpec,
    road: Road,
    dof_names: Vec<String>,
    state_names: Vec<String>,
    state_units: Vec<&'static str>,
    mass: Vec<f64>,
    elements: Vec<Element>,
    /// Global guard id -> (element, local guard).
    guards: Vec<(usize, usize)>,
    /// Per track: the road under it, in time.
    tracks: Vec<TrackInput>,
    /// The angular frequency of a harmonic road (0 otherwise).
    omega: f64,
    modes: usize,
    q_static: Vec<f64>,
    /// Per body: its (heave, pitch, roll) degree-of-freedom indices.
    body_dofs: Vec<(usize, Option<usize>, Option<usize>)>,
    /// Coordinates holding the stiff elements' extensions, when the vehicle has any.
    relative: Option<relative::Relative>,
}

/// Largest ratio of two element stiffnesses in one vehicle. The state-space matrix holds a
/// soft element's rate beside a stiff one's only to about `eps * ratio` of itself (the
/// entries of the stiff element cancel in the soft one's direction); beyond 1e12 that is
/// 2e-4, and the response of the soft element is no longer what was asked for. The exact
/// integrator works around it for stiff elements between bodies (their extensions become
/// coordinates, [`RELATIVE_STIFFNESS`]), but the model's own right-hand side, which RK45
/// integrates, and every output are formed in the state's coordinates. Measured below it
/// against a 50-digit reference (a quarter car, spring rate over tyre rate 5e6, README
/// *Accuracy limits*): the exact integrator's state within 3e-13 after 0.2 s, with the
/// reference's switch sequence over the first 0.065 s (472 damper switches).
pub const MAX_STIFFNESS_RATIO: f64 = 1e12;

/// Fastest rate of motion a model may have \[1/s\]: `sqrt(k j^2 / m)` and `c j^2 / m` of every
/// element on every degree of freedom it moves. A vehicle's fastest modes are below 1e6 1/s
/// (a 1e12 N/m element on a 45 kg wheel is 1.5e5); beyond 1e9 a value or its unit is wrong.
pub const MAX_RATE: f64 = 1e9;

fn bad(field: String, why: impl Into<String>) -> Error {
    Error::InvalidModel {
        field,
        why: why.into(),
    }
}

/// The row `j` with `z_point = j . q` of the body point `r` (`<body>` or `<body>.<point>`).
fn point_row(
    spec: &VehicleSpec,
    body_dofs: &[(usize, Option<usize>, Option<usize>)],
    field: String,
    r: &str,
) -> Result<DVector<f64>> {
    let n = spec.dof();
    let (body, pt) = match r.split_once('.') {
        Some((b, p)) => (b, Some(p)),
        None => (r, None),
    };
    let Some(bi) = spec.bodies.iter().position(|b| b.name == body) else {
        return Err(bad(field, format!("no body named `{body}`")));
    };
    let xy = match pt {
        None => [0.0, 0.0],
        Some(p) => *spec.bodies[bi].points.get(p).ok_or_else(|| {
            bad(
                field.clone(),
                format!("body `{body}` has no point named `{p}`"),
            )
        })?,
    };
    let (h, pitch, roll) = body_dofs[bi];
    let mut j = DVector::zeros(n);
    j[h] = 1.0;
    if let Some(p) = pitch {
        j[p] = xy[0];
    }
    if let Some(r) = roll {
        j[r] = xy[1];
    }
    Ok(j)
}

fn finite_positive(field: String, v: Option<f64>, what: &str) -> Result<f64> {
    match v {
        None => Err(bad(field, format!("required: {what}"))),
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        Some(v) => Err(bad(
            field,
            format!("= {}: {what}; must be finite and > 0", num(v)),
        )),
    }
}

fn finite_non_negative(field: String, v: Option<f64>, what: &str) -> Result<f64> {
    match v {
        None => Ok(0.0),
        Some(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Some(v) => Err(bad(
            field,
            format!("= {}: {what}; must be finite and >= 0", num(v)),
        )),
    }
}

impl VehicleSpec {
    /// Degrees of freedom: one heave per body, plus pitch and roll where given.
    pub fn dof(&self) -> usize {
        self.bodies
            .iter()
            .map(|b| 1 + b.pitch_inertia.is_some() as usize + b.roll_inertia.is_some() as usize)
            .sum()
    }

    /// The state dimension (twice [`dof`](Self::dof)).
    pub fn state_dim(&self) -> usize {
        2 * self.dof()
    }
}

impl<const N: usize> Vehicle<N> {
    /// Assemble `spec` for the road input `road`. Every field is checked; an error names the
    /// first bad one by its path (`elements[2].stiffness`).
    pub fn new(spec: &VehicleSpec, road: impl Into<Road>) -> Result<Self> {
        let road: Road = road.into();
        let n = spec.dof();
        if spec.bodies.is_empty() {
            return Err(bad("bodies".into(), "a vehicle needs at least one body"));
        }
        if n > MAX_DOF {
            return Err(bad(
                "bodies".into(),
                format!("{n} degrees of freedom; at most {MAX_DOF} are supported"),
            ));
        }
        if 2 * n != N {
            return Err(bad(
                "bodies".into(),
                format!(
                    "this model has {n} degrees of freedom, so {} states; it was assembled as Vehicle::<{N}>",
                    2 * n
                ),
            ));
        }
        if !(spec.gravity.is_finite() && spec.gravity >= 0.0) {
            return Err(bad(
                "gravity".into(),
                format!("= {}: must be finite and >= 0 [m/s^2]", spec.gravity),
            ));
        }
        let mut omega = 0.0;
        match &road {
            Road::Harmonic(h) => {
                if !(h.amplitude.is_finite() && h.amplitude >= 0.0 && h.amplitude <= 1e6) {
                    return Err(Error::InvalidParameter {
                        name: "amplitude",
                        value: h.amplitude,
                        why: "the road amplitude must be finite, >= 0 and at most 1e6",
                    });
                }
                if !(h.freq_hz.is_finite() && h.freq_hz > 0.0 && h.freq_hz <= 1e5) {
                    return Err(Error::InvalidParameter {
                        name: "freq_hz",
                        value: h.freq_hz,
                        why: "the excitation frequency must be finite, > 0 and at most 1e5 Hz",
                    });
                }
                omega = 2.0 * std::f64::consts::PI * h.freq_hz;
            }
            Road::Surfaces { tracks, .. } => {
                if let Some((name, _)) = tracks
                    .iter()
                    .find(|(name, _)| !spec.tracks.iter().any(|t| &t.name == name))
                {
                    return Err(bad(
                        "tracks".into(),
                        format!("the road names a track `{name}` the model does not have"),
                    ));
                }
            }
        }
        // Degrees of freedom.
        let mut dof_names = Vec::new();
        let mut mass = Vec::new();
        let mut body_dofs = Vec::new(); // (heave, pitch, roll) indices
        let mut dof_fields = Vec::new(); // the field that sets each degree of freedom's mass
        for (i, b) in spec.bodies.iter().enumerate() {
            let f = |name: &str| format!("bodies[{i}].{name}");
            check_name(&f("name"), &b.name)?;
            if spec.bodies[..i].iter().any(|o| o.name == b.name) {
                return Err(bad(f("name"), format!("`{}` names two bodies", b.name)));
            }
            let m = finite_positive(f("mass"), Some(b.mass), "mass [kg]")?;
            let heave = dof_names.len();
            dof_names.push(format!("{}.z", b.name));
            dof_fields.push(f("mass"));
            mass.push(m);
            let mut rot = |v: Option<f64>, what: &str, dof: &str| -> Result<Option<usize>> {
                match v {
                    None => Ok(None),
                    Some(_) => {
                        let i = finite_positive(f(what), v, "moment of inertia [kg m^2]")?;
                        dof_names.push(format!("{}.{dof}", b.name));
                        dof_fields.push(f(what));
                        mass.push(i);
                        Ok(Some(dof_names.len() - 1))
                    }
                }
            };
            let pitch = rot(b.pitch_inertia, "pitch_inertia", "pitch")?;
            let roll = rot(b.roll_inertia, "roll_inertia", "roll")?;
            for (p, xy) in &b.points {
                check_name(&f(&format!("points.{p}")), p)?;
                if !xy.iter().all(|v| v.is_finite() && v.abs() <= 1e3) {
                    return Err(bad(
                        f(&format!("points.{p}")),
                        "coordinates must be finite and within 1000 m",
                    ));
                }
                if xy[0] != 0.0 && pitch.is_none() {
                    return Err(bad(
                        f(&format!("points.{p}")),
                        format!(
                            "x = {} off the reference point, but body `{}` has no pitch_inertia",
                            xy[0], b.name
                        ),
                    ));
                }
                if xy[1] != 0.0 && roll.is_none() {
                    return Err(bad(
                        f(&format!("points.{p}")),
                        format!(
                            "y = {} off the reference point, but body `{}` has no roll_inertia",
                            xy[1], b.name
                        ),
                    ));
                }
            }
            body_dofs.push((heave, pitch, roll));
        }
        let mut state_names: Vec<String> = dof_names.clone();
        let mut state_units: Vec<&'static str> = dof_names
            .iter()
            .map(|d| if d.ends_with(".z") { "m" } else { "rad" })
            .collect();
        for d in &dof_names {
            let (b, k) = d.rsplit_once('.').expect("body.dof");
            state_names.push(match k {
                "z" => format!("{b}.vz"),
                k => format!("{b}.{k}_rate"),
            });
            state_units.push(if k == "z" { "m/s" } else { "rad/s" });
        }
        if let Some(v) = spec.speed
            && !(v.is_finite() && v > 0.0 && v <= 1e4)
        {
            return Err(bad(
                "speed".into(),
                format!("= {v}: must be finite, > 0 and at most 1e4 m/s"),
            ));
        }
        // Tracks and their delays.
        let x_front = spec
            .tracks
            .iter()
            .map(|t| t.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut tracks = Vec::new();
        for (i, t) in spec.tracks.iter().enumerate() {
            let f = |name: &str| format!("tracks[{i}].{name}");
            check_name(&f("name"), &t.name)?;
            if spec.tracks[..i].iter().any(|o| o.name == t.name) {
                return Err(bad(f("name"), format!("`{}` names two tracks", t.name)));
            }
            if !(t.x.is_finite() && t.x.abs() <= 1e3) {
                return Err(bad(f("x"), "must be finite and within 1000 m"));
            }
            if !(t.phase.is_finite() && t.phase.abs() <= 1e3) {
                return Err(bad(f("phase"), "must be finite and within 1000 rad"));
            }
            let delay = if t.x == x_front {
                0.0
            } else {
                match spec.speed {
                    Some(v) if v.is_finite() && v > 0.0 => (x_front - t.x) / v,
                    _ => {
                        return Err(bad(
                            "speed".into(),
                            "tracks lie at different x, so the speed [m/s, finite and > 0] that sets their delays is required",
                        ));
                    }
                }
            };
            tracks.push(TrackInput::new(&road, &t.name, t.phase, delay, spec.speed)?);
        }
        // Elements.
        let point = |field: String, r: &str| point_row(spec, &body_dofs, field, r);
        let mut elements: Vec<Element> = Vec::new();
        for (i, e) in spec.elements.iter().enumerate() {
            let f = |name: &str| format!("elements[{i}].{name}");
            check_name(&f("name"), &e.name)?;
            if spec.elements[..i].iter().any(|o| o.name == e.name) {
                return Err(bad(f("name"), format!("`{}` names two elements", e.name)));
            }
            let kind = e.kind;
            let allowed = kind.fields();
            let given = [
                ("top", e.top.is_some()),
                ("bottom", e.bottom.is_some()),
                ("road", e.road.is_some()),
                ("left", e.left.is_some()),
                ("right", e.right.is_some()),
                ("stiffness", e.stiffness.is_some()),
                ("damping", e.damping.is_some()),
                ("slopes", e.slopes.is_some()),
                ("breakpoints", e.breakpoints.is_some()),
                ("clearance", e.clearance.is_some()),
                ("lift_off", e.lift_off.is_some()),
            ];
            if let Some((field, _)) = given.iter().find(|(k, g)| *g && !allowed.contains(k)) {
                return Err(bad(
                    f(field),
                    format!(
                        "a {} has no `{field}` (its fields: {})",
                        kind.name(),
                        allowed.join(", ")
                    ),
                ));
            }
            // Kinematics.
            let (j, road_terms) = if kind == ElementKind::AntiRollBar {
                let side = |field: &str, r: &Option<String>| -> Result<&Element> {
                    let Some(r) = r else {
                        return Err(bad(
                            f(field),
                            "required: the name of an element defined above",
                        ));
                    };
                    elements.iter().find(|o| &o.name == r).ok_or_else(|| {
                        bad(f(field), format!("no element named `{r}` above this one"))
                    })
                };
                let (l, r) = (side("left", &e.left)?, side("right", &e.right)?);
                let mut road = l.road.clone();
                road.extend(r.road.iter().map(|&(t, s)| (t, -s)));
                (&l.j - &r.j, road)
            } else {
                let Some(top) = &e.top else {
                    return Err(bad(f("top"), "required: `<body>` or `<body>.<point>`"));
                };
                let mut j = point(f("top"), top)?;
                if let Some(b) = &e.bottom {
                    if e.road.is_some() {
                        return Err(bad(
                            f("road"),
                            "an element stands either on a body (`bottom`) or on the road, not both",
                        ));
                    }
                    j -= point(f("bottom"), b)?;
                }
                let mut road = Vec::new();
                if let Some(r) = &e.road {
                    let Some(t) = spec.tracks.iter().position(|t| &t.name == r) else {
                        return Err(bad(f("road"), format!("no track named `{r}`")));
                    };
                    road.push((t, -1.0));
                }
                (j, road)
            };
            if j.iter().all(|&v| v == 0.0) {
                return Err(bad(
                    f("top"),
                    "the element's deflection does not depend on any degree of freedom (both ends on the same point?)",
                ));
            }
            let (laws, names, nominal, guards, watch, breakpoints) = regimes(e, i)?;
            elements.push(Element {
                name: e.name.clone(),
                kind,
                j,
                road: road_terms,
                laws,
                regime_names: names,
                nominal,
                f0: 0.0,
                guards,
                watch,
                first_guard: 0,
                stride: 0,
                breakpoints,
            });
        }
        // Stiffnesses so far apart that f64 cannot hold them in one state-space matrix:
        // the soft element's rate is a small difference of the stiff one's entries.
        let rate = Element::stiffness;
        let stiff =
            (0..elements.len()).max_by(|&a, &b| rate(&elements[a]).total_cmp(&rate(&elements[b])));
        let soft = (0..elements.len())
            .filter(|&i| rate(&elements[i]) > 0.0)
            .min_by(|&a, &b| rate(&elements[a]).total_cmp(&rate(&elements[b])));
        if let (Some(a), Some(b)) = (stiff, soft) {
            let ratio = rate(&elements[a]) / rate(&elements[b]);
            if ratio > MAX_STIFFNESS_RATIO {
                return Err(bad(
                    format!("elements[{a}]"),
                    format!(
                        "`{}` is {ratio:.1e} times stiffer than `{}` (at most {MAX_STIFFNESS_RATIO:.0e}): in f64 the state-space matrix holds the softer rate only to about {:.0e} of itself; soften the stiff element or join the bodies it connects",
                        elements[a].name,
                        elements[b].name,
                        f64::EPSILON * ratio
                    ),
                ));
            }
        }
        // Time scales no integrator can follow (a mass in grams typed as kilograms is fine; a
        // denormal mass is not): refused here, naming the mass, not mid-run naming a mode.
        for (ei, e) in elements.iter().enumerate() {
            for l in &e.laws {
                for (i, &ji) in e.j.iter().enumerate() {
                    if ji == 0.0 {
                        continue;
                    }
                    let stiff = (l.k.abs() * ji * ji / mass[i]).sqrt();
                    let damp = l.c.abs() * ji * ji / mass[i];
                    let by_stiffness = stiff.is_nan() || stiff >= damp || damp.is_nan();
                    let rate = if by_stiffness { stiff } else { damp };
                    if rate.is_nan() || rate > MAX_RATE {
                        let (field, value) = if by_stiffness {
                            ("stiffness", format!("{} N/m", num(l.k.abs())))
                        } else if spec.elements[ei].slopes.is_some() {
                            ("slopes", format!("{} N s/m", num(l.c.abs())))
                        } else {
                            ("damping", format!("{} N s/m", num(l.c.abs())))
                        };
                        // Name the value that is out of any vehicle's range: a mass below a
                        // gram (or 1e-3 kg m^2), else the element's rate.
                        let at = if mass[i] < 1e-3 {
                            dof_fields[i].clone()
                        } else {
                            format!("elements[{ei}].{field}")
                        };
                        return Err(bad(
                            at,
                            format!(
                                "`{}` ({value}) on {} (`{}` = {}) moves at a rate of {rate:.1e} 1/s (at most {MAX_RATE:.0e}); check the values and their units",
                                e.name,
                                dof_names[i],
                                dof_fields[i],
                                num(mass[i]),
                            ),
                        ));
                    }
                }
            }
        }
        // Static equilibrium under gravity, all elements nominal: P^T K P r = P^T g in the
        // stiff elements' relative coordinates (q = P r, each element's deflection w . r with
        // w = P^T j), so that a stiff element's static deflection is not a difference of two
        // nearly equal displacements; P = I without stiff elements.
        let relative = relative::Relative::of(&elements, &mass);
        let rows: Vec<DVector<f64>> = elements
            .iter()
            .map(|e| {
                relative
                    .as_ref()
                    .map_or_else(|| e.j.clone(), |r| r.row(&e.j))
            })
            .collect();
        let mut k = DMatrix::<f64>::zeros(n, n);
        for (e, w) in elements.iter().zip(&rows) {
            k += e.laws[e.nominal].k * w * w.transpose();
        }
        let mut g = DVector::<f64>::zeros(n);
        for (i, d) in dof_names.iter().enumerate() {
            if d.ends_with(".z") {
                g[i] = -spec.gravity * mass[i];
            }
        }
        if let Some(r) = &relative {
            g = r.row(&g);
        }
        let r_static = if spec.gravity == 0.0 {
            DVector::zeros(n)
        } else {
            k.clone().lu().solve(&g).filter(|q| q.iter().all(|v| v.is_finite())).ok_or_else(|| {
                bad(
                    "elements".into(),
                    "the model has no static equilibrium under gravity: its stiffness matrix (springs, tyres and anti-roll bars) is singular; is every body held by a spring?",
                )
            })?
        };
        let q_static = relative
            .as_ref()
            .map_or_else(|| r_static.clone(), |r| r.state(&r_static));
        for (i, (e, w)) in elements.iter_mut().zip(&rows).enumerate() {
            let law = e.laws[e.nominal];
            e.f0 = law.k * w.dot(&r_static) + law.f;
            if e.kind == ElementKind::Tyre && e.laws.len() == 2 {
                let kt = law.k;
                let s0 = -e.f0 / kt;
                if !(s0 > 0.0 && s0.is_finite()) {
                    return Err(bad(
                        format!("elements[{i}]"),
                        format!(
                            "tyre `{}` carries no load at rest (static compression {s0} m); a tyre that may lift off must be loaded",
                            e.name
                        ),
                    ));
                }
                // The contact law carries the static load; the guard is s0 - d.
                e.laws[0].f = e.f0;
                e.guards[0].offset = s0;
                e.breakpoints = vec![s0];
            } else if matches!(
                e.kind,
                ElementKind::Spring | ElementKind::AntiRollBar | ElementKind::Tyre
            ) {
                e.laws[0].f = e.f0;
            }
        }
        // Mixed-radix mode numbering and global guard ids.
        let mut modes: usize = 1;
        let mut guards = Vec::new();
        for (ei, e) in elements.iter_mut().enumerate() {
            e.first_guard = guards.len();
            for l in 0..e.guards.len() {
                guards.push((ei, l));
            }
            if e.laws.len() > 1 {
                e.stride = modes as u32;
                modes = modes.saturating_mul(e.laws.len());
                if modes > super::declared::MAX_DECLARED_MODES {
                    return Err(bad(
                        "elements".into(),
                        format!(
                            "the elements' regimes combine into more than {} modes",
                            super::declared::MAX_DECLARED_MODES
                        ),
                    ));
                }
            }
        }
        Ok(Vehicle {
            relative,
            spec: spec.clone(),
            road,
            dof_names,
            state_names,
            state_units,
            mass,
            elements,
            guards,
            tracks,
            omega,
            modes,
            q_static: q_static.iter().copied().collect(),
            body_dofs,
        })
    }

    /// Assemble and wrap as a runnable system.
    pub fn system(spec: &VehicleSpec, road: impl Into<Road>) -> Result<Declared<Self, N>> {
        Declared::new(Self::new(spec, road)?)
    }

    /// The vertical displacement of body point `name` (`<body>` or `<body>.<point>`) as a
    /// row over the degrees of freedom: `z = j . q`.
    pub fn point(&self, name: &str) -> Result<Vec<f64>> {
        point_row(&self.spec, &self.body_dofs, "point".into(), name)
            .map(|j| j.iter().copied().collect())
    }

    /// The description it was assembled from.
    pub fn spec(&self) -> &VehicleSpec {
        &self.spec
    }

    /// The road input.
    pub fn road(&self) -> &Road {
        &self.road
    }

    /// Names of the state components: the degrees of freedom (`body.z`, `body.pitch`,
    /// `body.roll`), then their rates (`body.vz`, `body.pitch_rate`, `body.roll_rate`).
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// Names of the degrees of freedom (`body.z`, `body.pitch`, `body.roll`).
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }

    /// Units of the state components (`m`, `rad`, `m/s`, `rad/s`).
    pub fn state_units(&self) -> &[&'static str] {
        &self.state_units
    }

    /// The index of the state component named `name`.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state_names.iter().position(|n| n == name)
    }

    /// The diagonal of the mass matrix (masses \[kg\], inertias \[kg m²\]), by degree of
    /// freedom.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// The static displacement under gravity from the elements' free positions \[m, rad\], by
    /// degree of freedom (the state is measured from it).
    pub fn static_displacement(&self) -> &[f64] {
        &self.q_static
    }

    /// Names of the elements, in order.
    pub fn element_names(&self) -> Vec<&str> {
        self.elements.iter().map(|e| e.name.as_str()).collect()
    }

    /// The static force of each element at equilibrium \[N\] (positive in tension; a loaded
    /// tyre's is negative).
    pub fn static_forces(&self) -> Vec<f64> {
        self.elements.iter().map(|e| e.f0).collect()
    }

    /// The element of guard `guard` (its index).
    pub fn guard_element(&self, guard: usize) -> Option<usize> {
        self.guards.get(guard).map(|&(e, _)| e)
    }

    /// The regime of every element in `mode` (indices into [`regime_names`](Self::regime_names)).
    pub fn regimes(&self, mode: VehicleMode) -> Vec<usize> {
        self.elements.iter().map(|e| regime_of(e, mode)).collect()
    }

    /// The regime names of element `element`.
    pub fn regime_names(&self, element: usize) -> &[String] {
        &self.elements[element].regime_names
    }

    /// The name of element `element`'s regime in `mode`.
    pub fn regime_name(&self, element: usize, mode: VehicleMode) -> &str {
        let e = &self.elements[element];
        &e.regime_names[regime_of(e, mode)]
    }

    /// `element=regime` for every element with more than one regime, space-separated.
    pub fn mode_label(&self, mode: VehicleMode) -> String {
        let parts: Vec<String> = self
            .elements
            .iter()
            .filter(|e| e.laws.len() > 1)
            .map(|e| format!("{}={}", e.name, e.regime_names[regime_of(e, mode)]))
            .collect();
        if parts.is_empty() {
            "linear".into()
        } else {
            parts.join(" ")
        }
    }

    /// The road height of track `track` at `t` \[m\] and its rate \[m/s\].
    pub fn track(&self, track: usize, t: f64) -> (f64, f64) {
        self.tracks[track].at(t)
    }

    /// Delay of each track \[s\].
    pub fn track_delays(&self) -> Vec<f64> {
        self.tracks.iter().map(|t| t.delay).collect()
    }

    fn deflection(&self, e: &Element, t: f64, x: &State<N>) -> (f64, f64) {
        self.deflection_on(e, x, |tr| self.track(tr, t))
    }

    /// [`Self::deflection`] with the height and rate of each track from `track`.
    #[inline]
    fn deflection_on(
        &self,
        e: &Element,
        x: &State<N>,
        track: impl Fn(usize) -> (f64, f64),
    ) -> (f64, f64) {
        let n = N / 2;
        let (mut d, mut v) = (0.0, 0.0);
        for i in 0..n {
            d += e.j[i] * x[i];
            v += e.j[i] * x[n + i];
        }
        for &(tr, s) in &e.road {
            let (z, zd) = track(tr);
            d += s * z;
            v += s * zd;
        }
        (d, v)
    }

    /// The force of element `e` in `mode` at deflection and rate `(d, v)`.
    #[inline]
    fn force(e: &Element, mode: VehicleMode, (d, v): (f64, f64)) -> f64 {
        let law = e.laws[regime_of(e, mode)];
        law.k * d + law.c * v + law.f
    }

    /// The deflection (extension from static, m) and its rate (m/s) of every element at
    /// `(t, x)`.
    pub fn deflections(&self, t: f64, x: &State<N>) -> Vec<(f64, f64)> {
        self.elements
            .iter()
            .map(|e| self.deflection(e, t, x))
            .collect()
    }

    /// The force of every element at `(t, x)` in `mode` \[N\] (positive in tension, static
    /// loads included).
    pub fn forces(&self, mode: VehicleMode, t: f64, x: &State<N>) -> Vec<f64> {
        self.elements
            .iter()
            .map(|e| Self::force(e, mode, self.deflection(e, t, x)))
            .collect()
    }

    /// Element `element` as linear forms, for frequency responses: its deflection
    /// `d = j . q + sum s z_track` and rate `v = j . dq/dt + sum s dz_track/dt` (`j` over the
    /// degrees of freedom, `road` as `(track, s)`), and its law in `mode`, force
    /// `stiffness d + damping v` plus a constant.
    pub fn element_form(&self, element: usize, mode: VehicleMode) -> ElementForm {
        let e = &self.elements[element];
        let law = e.laws[regime_of(e, mode)];
        ElementForm {
            j: e.j.iter().copied().collect(),
            road: e.road.clone(),
            stiffness: law.k,
            damping: law.c,
        }
    }

    /// How the road under track `track` enters the flow in `mode`: `(b_z, b_zd)` with
    /// `dx/dt = A x + b_z z + b_zd dz/dt + ...`, the columns of a frequency response to that
    /// track's height.
    pub fn road_input(&self, mode: VehicleMode, track: usize) -> (State<N>, State<N>) {
        let n = N / 2;
        let (mut bz, mut bzd) = (State::<N>::zeros(), State::<N>::zeros());
        for e in &self.elements {
            let law = e.laws[regime_of(e, mode)];
            for &(tr, s) in &e.road {
                if tr != track {
                    continue;
                }
                for i in 0..n {
                    bz[n + i] -= law.k * s * e.j[i] / self.mass[i];
                    bzd[n + i] -= law.c * s * e.j[i] / self.mass[i];
                }
            }
        }
        (bz, bzd)
    }

    /// The elements whose extension is a coordinate of its own in the matrices the exact
    /// integrator decomposes (those [`RELATIVE_STIFFNESS`] times stiffer than the softest
    /// element, stiffest first; see [`PiecewiseLinear::coordinates`]), by index. Empty for a
    /// vehicle without stiff elements, whose matrices are the state's own.
    ///
    /// [`PiecewiseLinear::coordinates`]: crate::model::PiecewiseLinear::coordinates
    pub fn relative_elements(&self) -> Vec<usize> {
        self.relative
            .as_ref()
            .map_or_else(Vec::new, |r| r.pivots.iter().map(|&(e, _)| e).collect())
    }

    /// The kind of element `element`.
    pub fn element_kind(&self, element: usize) -> ElementKind {
        self.elements[element].kind
    }

    /// Whether element `element` connects two bodies (a suspension element) rather than a
    /// body and the road.
    pub fn between_bodies(&self, element: usize) -> bool {
        self.elements[element].road.is_empty()
    }

    /// The mode whose regimes hold at `(t, x)`: every damper in the regime of its velocity
    /// (breakpoints half-open), stops engaged beyond their clearance, tyres off the road where
    /// their compression is negative. A state on a switching surface is settled further by
    /// [`resolve_start_mode`](crate::model::HybridSystem::resolve_start_mode) at the start of
    /// a run.
    pub fn mode_at(&self, t: f64, x: &State<N>) -> VehicleMode {
        self.mode_on(x, |tr| self.track(tr, t))
    }

    /// The mode at state `x` with each track's height and rate from `track`.
    fn mode_on(&self, x: &State<N>, track: impl Fn(usize) -> (f64, f64) + Copy) -> VehicleMode {
        let mut id = 0u32;
        for e in &self.elements {
            if e.laws.len() < 2 {
                continue;
            }
            let (d, v) = self.deflection_on(e, x, track);
            id += regime_at(e, d, v) as u32 * e.stride;
        }
        VehicleMode(id)
    }

    /// The regimes each element can take at rest (state zero, every road at zero): per element,
    /// its regime there first, then the regime across a breakpoint it sits on (a damper at
    /// zero velocity on a breakpoint at zero, a stop exactly at its clearance, a tyre at zero
    /// load), if any.
    pub fn regimes_at_rest(&self) -> Vec<Vec<usize>> {
        let x = State::<N>::zeros();
        self.elements
            .iter()
            .map(|e| {
                if e.laws.len() < 2 {
                    return vec![0];
                }
                let (d, v) = self.deflection_on(e, &x, |_| (0.0, 0.0));
                let r = regime_at(e, d, v);
                let on_edge = match e.kind {
                    ElementKind::Damper => e.breakpoints.contains(&v),
                    ElementKind::BumpStop => d + e.breakpoints[0] == 0.0,
                    ElementKind::ReboundStop => d - e.breakpoints[0] == 0.0,
                    ElementKind::Tyre => e.breakpoints[0] - d == 0.0,
                    _ => false,
                };
                match (e.kind, on_edge) {
                    (ElementKind::Damper, true) if r > 0 => vec![r, r - 1],
                    (ElementKind::Damper, _) | (_, false) => vec![r],
                    (_, true) => vec![r, 1 - r],
                }
            })
            .collect()
    }

    /// The mode at rest (state zero, every road at zero).
    pub fn mode_at_rest(&self) -> VehicleMode {
        self.mode_on(&State::<N>::zeros(), |_| (0.0, 0.0))
    }

    /// The mode in which element `i` is in regime `regimes[i]` (indices into
    /// [`regime_names`](Self::regime_names)); `None` when the list has the wrong length or a
    /// regime does not exist.
    pub fn mode_of(&self, regimes: &[usize]) -> Option<VehicleMode> {
        if regimes.len() != self.elements.len() {
            return None;
        }
        let mut id = 0u32;
        for (e, &r) in self.elements.iter().zip(regimes) {
            if r >= e.laws.len().max(1) {
                return None;
            }
            if e.laws.len() > 1 {
                id += r as u32 * e.stride;
            }
        }
        Some(VehicleMode(id))
    }

    /// The initial-value problem from rest at static equilibrium (state zero) at `t = 0`.
    pub fn ivp_at_rest(&self, t_end: f64) -> Ivp<VehicleMode, N> {
        let x0 = State::<N>::zeros();
        Ivp {
            t0: 0.0,
            t_end,
            x0,
            mode: self.mode_at(0.0, &x0),
        }
    }

    /// The excitation angular frequency of a harmonic road \[rad/s\] (0 for other roads).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    fn time_terms(&self, e: &Element, rate: bool, scale: f64) -> TimeFunction {
        let mut h = Forcing::none();
        for &(tr, s) in &e.road {
            let ti = &self.tracks[tr];
            for &(p, w) in &ti.harmonics {
                // z = Re(-i P e^{iwt}), dz/dt = Re(w P e^{iwt})
                let c = if rate {
                    p * w
                } else {
                    Complex::new(0.0, -1.0) * p
                };
                h.terms.push(ExpPolyTerm {
                    coeff: CVector::<1>::new(c * (s * scale)),
                    rate: Complex::new(0.0, w),
                    power: 0,
                });
            }
            if let Some(pr) = &ti.profile {
                h = h.with_input(pr.clone(), u32::from(rate), State::<1>::new(s * scale));
            }
        }
        h.merged()
    }
}

/// The regime of element `e` at deflection `d` and extension rate `v`.
fn regime_at(e: &Element, d: f64, v: f64) -> usize {
    match e.kind {
        ElementKind::Damper => e.breakpoints.iter().filter(|&&b| b <= v).count(),
        ElementKind::BumpStop => usize::from(d + e.breakpoints[0] < 0.0),
        ElementKind::ReboundStop => usize::from(d - e.breakpoints[0] > 0.0),
        ElementKind::Tyre => usize::from(e.breakpoints[0] - d < 0.0),
        _ => 0,
    }
}

fn regime_of(e: &Element, mode: VehicleMode) -> usize {
    if e.laws.len() < 2 {
        0
    } else {
        (mode.0 / e.stride) as usize % e.laws.len()
    }
}

fn check_name(field: &str, name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(bad(
            field.into(),
            format!(
                "`{}`: a name is 1 to 64 characters of letters, digits, `_` and `-`",
                crate::error::clip(name)
            ),
        ))
    }
}

type Regimes = (
    Vec<Law>,
    Vec<String>,
    usize,
    Vec<LocalGuard>,
    Vec<Vec<(usize, Direction, usize)>>,
    Vec<f64>,
);

/// The regimes, nominal regime, guards and transitions of element `i`.
fn regimes(e: &ElementSpec, i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let lin = |k: f64, c: f64| Law { k, c, f: 0.0 };
    let one = |law: Law| -> Regimes {
        (
            vec![law],
            vec!["linear".into()],
            0,
            vec![],
            vec![vec![]],
            vec![],
        )
    };
    Ok(match e.kind {
        ElementKind::Spring | ElementKind::AntiRollBar => one(lin(
            finite_positive(f("stiffness"), e.stiffness, "stiffness [N/m]")?,
            0.0,
        )),
        ElementKind::Damper => match (&e.slopes, &e.breakpoints, e.damping) {
            (None, None, Some(_)) => one(lin(
                0.0,
                finite_non_negative(f("damping"), e.damping, "damping [N s/m]")?,
            )),
            (Some(slopes), Some(bps), None) => pwl_damper(e, slopes, bps, i)?,
            (Some(_), None, _) => {
                return Err(bad(
                    f("breakpoints"),
                    "required with `slopes`: the velocities between them [m/s], one fewer than the slopes",
                ));
            }
            (None, Some(_), _) => {
                return Err(bad(f("slopes"), "required with `breakpoints` [N s/m]"));
            }
            (Some(_), _, Some(_)) => {
                return Err(bad(
                    f("damping"),
                    "give either `damping` (linear) or `slopes` and `breakpoints`, not both",
                ));
            }
            (None, None, None) => {
                return Err(bad(
                    f("damping"),
                    "required: `damping` [N s/m], or `slopes` [N s/m] and `breakpoints` [m/s]",
                ));
            }
        },
        ElementKind::BumpStop | ElementKind::ReboundStop => {
            let k = finite_positive(f("stiffness"), e.stiffness, "stiffness [N/m]")?;
            let c = finite_non_negative(f("damping"), e.damping, "damping [N s/m]")?;
            let s = finite_positive(f("clearance"), e.clearance, "clearance from static [m]")?;
            let bump = e.kind == ElementKind::BumpStop;
            let (sign_off, into, out) = if bump {
                (s, Direction::Falling, Direction::Rising)
            } else {
                (-s, Direction::Rising, Direction::Falling)
            };
            (
                vec![
                    Law {
                        k: 0.0,
                        c: 0.0,
                        f: 0.0,
                    },
                    Law {
                        k,
                        c,
                        f: k * sign_off,
                    },
                ],
                vec!["free".into(), "engaged".into()],
                0,
                vec![LocalGuard {
                    name: e.name.clone(),
                    on_rate: false,
                    sign: 1.0,
                    offset: sign_off,
                }],
                vec![vec![(0, into, 1)], vec![(0, out, 0)]],
                vec![s],
            )
        }
        ElementKind::Tyre => {
            let k = finite_positive(f("stiffness"), e.stiffness, "stiffness [N/m]")?;
            let c = finite_non_negative(f("damping"), e.damping, "damping [N s/m]")?;
            if e.lift_off == Some(false) {
                one(lin(k, c))
            } else {
                // The offset (static compression) and the contact law's constant are set
                // once the static loads are known.
                (
                    vec![
                        lin(k, c),
                        Law {
                            k: 0.0,
                            c: 0.0,
                            f: 0.0,
                        },
                    ],
                    vec!["contact".into(), "airborne".into()],
                    0,
                    vec![LocalGuard {
                        name: e.name.clone(),
                        on_rate: false,
                        sign: -1.0,
                        offset: 0.0,
                    }],
                    vec![
                        vec![(0, Direction::Falling, 1)],
                        vec![(0, Direction::Rising, 0)],
                    ],
                    vec![0.0],
                )
            }
        }
    })
}

fn pwl_damper(e: &ElementSpec, slopes: &[f64], bps: &[f64], i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let n = slopes.len();
    if n == 0 || n > MAX_SLOPES {
        return Err(bad(
            f("slopes"),
            format!("{n} slopes; give 1 to {MAX_SLOPES}"),
        ));
    }
    if bps.len() + 1 != n {
        return Err(bad(
            f("breakpoints"),
            format!(
                "{} breakpoints for {n} slopes; there must be one fewer breakpoints than slopes",
                bps.len()
            ),
        ));
    }
    for (k, &c) in slopes.iter().enumerate() {
        if !(c.is_finite() && c >= 0.0) {
            return Err(bad(
                f(&format!("slopes[{k}]")),
                format!("= {c}: must be finite and >= 0 [N s/m]"),
            ));
        }
    }
    for (k, &v) in bps.iter().enumerate() {
        if !(v.is_finite() && v.abs() <= 1e3) {
            return Err(bad(
                f(&format!("breakpoints[{k}]")),
                format!("= {v}: must be finite and within 1000 m/s"),
            ));
        }
        if k > 0 && v <= bps[k - 1] {
            return Err(bad(
                f(&format!("breakpoints[{k}]")),
                "breakpoints must increase strictly",
            ));
        }
    }
    // Regime r holds b[r-1] <= v < b[r]; the one holding v = 0 has zero offset.
    let r0 = bps.iter().filter(|&&b| b <= 0.0).count();
    let mut laws = vec![
        Law {
            k: 0.0,
            c: 0.0,
            f: 0.0
        };
        n
    ];
    laws[r0].c = slopes[r0];
    for r in r0 + 1..n {
        // continuity at b[r-1]
        let b = bps[r - 1];
        laws[r] = Law {
            k: 0.0,
            c: slopes[r],
            f: laws[r - 1].f + (slopes[r - 1] - slopes[r]) * b,
        };
    }
    for r in (0..r0).rev() {
        let b = bps[r];
        laws[r] = Law {
            k: 0.0,
            c: slopes[r],
            f: laws[r + 1].f + (slopes[r + 1] - slopes[r]) * b,
        };
    }
    // Names: regimes below zero velocity are compression, above rebound, numbered outwards
    // when a side has more than one.
    let below: Vec<usize> = (0..n).filter(|&r| r < n - 1 && bps[r] <= 0.0).collect();
    let above: Vec<usize> = (0..n).filter(|&r| r > 0 && bps[r - 1] >= 0.0).collect();
    let names = (0..n)
        .map(|r| {
            if let Some(k) = below.iter().rev().position(|&q| q == r) {
                if below.len() == 1 {
                    "compression".into()
                } else {
                    format!("compression{}", k + 1)
                }
            } else if let Some(k) = above.iter().position(|&q| q == r) {
                if above.len() == 1 {
                    "rebound".into()
                } else {
                    format!("rebound{}", k + 1)
                }
            } else {
                "centre".into()
            }
        })
        .collect();
    let guards = bps
        .iter()
        .enumerate()
        .map(|(k, &b)| LocalGuard {
            name: if n == 2 {
                e.name.clone()
            } else {
                format!("{}#{}", e.name, k + 1)
            },
            on_rate: true,
            sign: 1.0,
            offset: -b,
        })
        .collect();
    let watch = (0..n)
        .map(|r| {
            let mut w = Vec::new();
            if r + 1 < n {
                w.push((r, Direction::Rising, r + 1));
            }
            if r > 0 {
                w.push((r - 1, Direction::Falling, r - 1));
            }
            w
        })
        .collect();
    Ok((laws, names, r0, guards, watch, bps.to_vec()))
}

impl<const N: usize> Declare<N> for Vehicle<N> {
    type Mode = VehicleMode;

    fn mode_count(&self) -> usize {
        self.modes
    }

    fn mode_index(&self, mode: VehicleMode) -> usize {
        mode.0 as usize
    }

    fn guard_count(&self) -> usize {
        self.guards.len()
    }

    fn guard_name(&self, guard: usize) -> String {
        let (e, l) = self.guards[guard];
        self.elements[e].guards[l].name.clone()
    }

    fn declare(&self, mode: VehicleMode) -> ModeSpec<VehicleMode, N> {
        let n = N / 2;
        let mut k = DMatrix::<f64>::zeros(n, n);
        let mut c = DMatrix::<f64>::zeros(n, n);
        let mut b = DVector::<f64>::zeros(n);
        // Road terms: per angular frequency, the generalised force's complex amplitude; per
        // profile and derivative order, its coefficient vector.
        let mut road: Vec<(f64, DVector<Complex<f64>>)> = Vec::new();
        let mut profile: Vec<(std::sync::Arc<super::profile::Profile>, u32, DVector<f64>)> =
            Vec::new();
        let mut guards = Vec::new();
        for e in &self.elements {
            let r = regime_of(e, mode);
            let law = e.laws[r];
            let jj = &e.j * e.j.transpose();
            k += law.k * &jj;
            c += law.c * &jj;
            // Generalised force -j F; the static loads cancel gravity, so only the
            // difference from the element's static force remains.
            b -= (law.f - e.f0) * &e.j;
            for &(tr, s) in &e.road {
                let ti = &self.tracks[tr];
                for &(p, w) in &ti.harmonics {
                    let amp = Complex::new(0.0, -1.0) * p * law.k + p * (w * law.c);
                    let slot = match road.iter().position(|(rw, _)| *rw == w) {
                        Some(i) => i,
                        None => {
                            road.push((w, DVector::zeros(n)));
                            road.len() - 1
                        }
                    };
                    for i in 0..n {
                        road[slot].1[i] -= amp * (s * e.j[i]);
                    }
                }
                if let Some(pr) = &ti.profile {
                    for (order, coef) in [(0u32, law.k), (1, law.c)] {
                        if coef == 0.0 {
                            continue;
                        }
                        let slot = match profile
                            .iter()
                            .position(|(q, o, _)| std::sync::Arc::ptr_eq(q, pr) && *o == order)
                        {
                            Some(i) => i,
                            None => {
                                profile.push((pr.clone(), order, DVector::zeros(n)));
                                profile.len() - 1
                            }
                        };
                        for i in 0..n {
                            profile[slot].2[i] -= coef * s * e.j[i];
                        }
                    }
                }
            }
            for &(l, dir, next) in &e.watch[r] {
                let lg = &e.guards[l];
                let mut cv = State::<N>::zeros();
                for i in 0..n {
                    cv[if lg.on_rate { n + i } else { i }] = lg.sign * e.j[i];
                }
                let guard = LinearGuard::affine(cv, lg.offset)
                    .plus_time(self.time_terms(e, lg.on_rate, lg.sign));
                let next_mode = VehicleMode(mode.0 - r as u32 * e.stride + next as u32 * e.stride);
                guards.push((
                    e.first_guard + l,
                    GuardSpec {
                        guard,
                        direction: dir,
                        action: Transition::to(next_mode),
                    },
                ));
            }
        }
        let mut a = SMatrix::<f64, N, N>::zeros();
        let mut fconst = State::<N>::zeros();
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            let m = self.mass[i];
            for j in 0..n {
                a[(n + i, j)] = -k[(i, j)] / m;
                a[(n + i, n + j)] = -c[(i, j)] / m;
            }
            fconst[n + i] = b[i] / m;
        }
        let mut forcing = Forcing::none();
        if fconst.iter().any(|&v| v != 0.0) {
            forcing = forcing.with(ExpPolyTerm::constant(fconst));
        }
        for (w, amp) in &road {
            let mut froad = CVector::<N>::zeros();
            for i in 0..n {
                froad[n + i] = amp[i] / self.mass[i];
            }
            if froad.iter().any(|v| v.re != 0.0 || v.im != 0.0) {
                forcing = forcing.with(ExpPolyTerm {
                    coeff: froad,
                    rate: Complex::new(0.0, *w),
                    power: 0,
                });
            }
        }
        for (pr, order, coef) in profile {
            let mut v = State::<N>::zeros();
            for i in 0..n {
                v[n + i] = coef[i] / self.mass[i];
            }
            if v.iter().any(|&c| c != 0.0) {
                forcing = forcing.with_input(pr, order, v);
            }
        }
        ModeSpec {
            matrix: a,
            forcing,
            guards,
        }
    }

    fn coordinates(&self, mode: VehicleMode) -> Option<Coordinates<N>> {
        let rel = self.relative.as_ref()?;
        Some(rel.coordinates(&self.elements, &self.mass, mode))
    }
}

/// Run `$body` with `$v` bound to the assembled [`Declared`] vehicle of the right state
/// dimension for `$spec` (1 to [`MAX_DOF`] degrees of freedom), and `N` to that dimension.
///
/// ```
/// use jounce::model::vehicle::{presets, HarmonicRoad, Vehicle};
/// let spec = presets::preset("half-car")?;
/// let road = HarmonicRoad { amplitude: 0.01, freq_hz: 1.5 };
/// let states = jounce::with_vehicle!(&spec, road, |car, N| {
///     car.description().state_names().len()
/// });
/// assert_eq!(states, 8);
/// # Ok::<(), jounce::Error>(())
/// ```
#[macro_export]
macro_rules! with_vehicle {
    ($spec:expr, $road:expr, |$v:ident, $n:ident| $body:expr) => {{
        let spec: &$crate::model::vehicle::VehicleSpec = $spec;
        let road: $crate::model::vehicle::Road = ($road).into();
        match spec.dof() {
            1 => $crate::with_vehicle!(@run spec, road, $v, $n, 2, $body),
            2 => $crate::with_vehicle!(@run spec, road, $v, $n, 4, $body),
            3 => $crate::with_vehicle!(@run spec, road, $v, $n, 6, $body),
            4 => $crate::with_vehicle!(@run spec, road, $v, $n, 8, $body),
            5 => $crate::with_vehicle!(@run spec, road, $v, $n, 10, $body),
            6 => $crate::with_vehicle!(@run spec, road, $v, $n, 12, $body),
            7 => $crate::with_vehicle!(@run spec, road, $v, $n, 14, $body),
            8 => $crate::with_vehicle!(@run spec, road, $v, $n, 16, $body),
            d => {
                let _ = $crate::model::vehicle::Vehicle::<2>::new(spec, road)?;
                unreachable!("a vehicle of {d} degrees of freedom is refused by Vehicle::new")
            }
        }
    }};
    (@run $spec:ident, $road:ident, $v:ident, $n:ident, $dim:literal, $body:expr) => {{
        #[allow(non_upper_case_globals, dead_code)]
        const $n: usize = $dim;
        let $v = $crate::model::vehicle::Vehicle::<$dim>::system($spec, $road.clone())?;
        $body
    }};
}

impl<const N: usize> crate::model::Described<N> for Declared<Vehicle<N>, N> {
    fn state_names(&self) -> Vec<String> {
        self.description().state_names.clone()
    }
    fn state_units(&self) -> Vec<String> {
        self.description()
            .state_units
            .iter()
            .map(|u| u.to_string())
            .collect()
    }
    fn output_names(&self) -> Vec<String> {
        let v = self.description();
        let mut names: Vec<String> = v
            .elements
            .iter()
            .map(|e| format!("{}.force", e.name))
            .collect();
        names.extend(v.spec.tracks.iter().map(|t| format!("road.{}", t.name)));
        names.extend(v.dof_names.iter().map(|d| format!("{d}.acc")));
        names
    }
    fn output_docs(&self) -> Vec<(String, String)> {
        let v = self.description();
        let mut docs: Vec<(String, String)> = v
            .elements
            .iter()
            .map(|e| {
                ("N".to_string(), format!("force of {} `{}`; positive in tension (a damper's in extension; a loaded tyre's is negative); static load included", e.kind.name(), e.name))
            })
            .collect();
        docs.extend(v.spec.tracks.iter().map(|t| {
            (
                "m".to_string(),
                format!("road height under track `{}`", t.name),
            )
        }));
        docs.extend(v.dof_names.iter().map(|d| {
            let unit = if d.ends_with(".z") {
                "m/s^2"
            } else {
                "rad/s^2"
            };
            (unit.to_string(), format!("acceleration of `{d}`"))
        }));
        docs
    }
    fn outputs(&self, mode: VehicleMode, t: f64, x: &State<N>, out: &mut Vec<f64>) {
        let v = self.description();
        // Each track's road once per sample (the forces of the tyres on it and its column).
        let roads: smallvec::SmallVec<[(f64, f64); 4]> =
            (0..v.tracks.len()).map(|i| v.track(i, t)).collect();
        out.extend(
            v.elements
                .iter()
                .map(|e| Vehicle::<N>::force(e, mode, v.deflection_on(e, x, |tr| roads[tr]))),
        );
        out.extend(roads.iter().map(|r| r.0));
        let dx = crate::model::HybridSystem::flow(self, mode, t, x);
        out.extend(dx.iter().skip(N / 2).copied());
    }
    fn mode_name(&self, mode: VehicleMode) -> String {
        self.description().mode_label(mode)
    }
    fn event_names(
        &self,
        guards: &[usize],
        before: VehicleMode,
        after: VehicleMode,
    ) -> (String, String, String) {
        let v = self.description();
        let mut els: Vec<usize> = guards.iter().filter_map(|&g| v.guard_element(g)).collect();
        els.dedup();
        let join =
            |f: &dyn Fn(usize) -> String| els.iter().map(|&i| f(i)).collect::<Vec<_>>().join("+");
        (
            join(&|i| v.elements[i].name.clone()),
            join(&|i| v.regime_name(i, before).to_string()),
            join(&|i| v.regime_name(i, after).to_string()),
        )
    }
}
