//! Assembly of a [`VehicleSpec`] into a [`Vehicle`]: every field checked (an error names the
//! first bad one by its path), the degrees of freedom and body points, the static
//! equilibrium under gravity, each element's regimes and guards, and the track inputs.

use std::borrow::Cow;

use super::*;

pub(super) fn bad(field: String, why: impl Into<String>) -> Error {
    Error::InvalidModel {
        field,
        why: why.into(),
    }
}

/// The row `j` with `z_point = j . q` of the body point `r` (`<body>` or `<body>.<point>`).
pub(super) fn point_row(
    bodies: &[BodySpec],
    body_dofs: &[(usize, Option<usize>, Option<usize>)],
    field: String,
    r: &str,
) -> Result<DVector<f64>> {
    let n: usize = (body_dofs.iter())
        .map(|(_, pitch, roll)| 1 + usize::from(pitch.is_some()) + usize::from(roll.is_some()))
        .sum();
    let (body, pt) = match r.split_once('.') {
        Some((b, p)) => (b, Some(p)),
        None => (r, None),
    };
    let Some(bi) = bodies.iter().position(|b| b.name == body) else {
        return Err(bad(field, format!("no body named `{body}`")));
    };
    let xy = match pt {
        None => [0.0, 0.0],
        Some(p) => *bodies[bi].points.get(p).ok_or_else(|| {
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

pub(super) fn finite_positive(field: String, v: Option<f64>, what: &str) -> Result<f64> {
    match v {
        None => Err(bad(field, format!("required: {what}"))),
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        Some(v) => Err(bad(
            field,
            format!("= {}: {what}; must be finite and > 0", num(v)),
        )),
    }
}

pub(super) fn finite_non_negative(field: String, v: Option<f64>, what: &str) -> Result<f64> {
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
    /// Degrees of freedom: one heave per body, plus pitch and roll where given, and one
    /// heave per seat.
    pub fn dof(&self) -> usize {
        let seats = (self.elements.iter())
            .filter(|e| e.kind == ElementKind::Seat)
            .count();
        self.bodies
            .iter()
            .map(|b| 1 + b.pitch_inertia.is_some() as usize + b.roll_inertia.is_some() as usize)
            .sum::<usize>()
            + seats
    }

    /// The state dimension (twice [`dof`](Self::dof)).
    pub fn state_dim(&self) -> usize {
        2 * self.dof()
    }
}

impl<const N: usize> Vehicle<N> {
    /// Assemble `spec` for the road input `road` ([`assemble`](fn@assemble)) as a vehicle of `N` states.
    /// Every field is checked; an error names the first bad one by its path
    /// (`elements[2].stiffness`).
    pub fn new(spec: &VehicleSpec, road: impl Into<Road>) -> Result<Self> {
        check_dimension(spec.dof(), N)?;
        Self::from_assembly(assemble(spec, road)?)
    }

    /// The vehicle of an assembly whose state dimension is `N` (an error otherwise).
    pub fn from_assembly(assembly: Assembly) -> Result<Self> {
        check_dimension(assembly.dof_names.len(), N)?;
        Ok(Vehicle { assembly })
    }

    /// Assemble and wrap as a runnable system.
    pub fn system(spec: &VehicleSpec, road: impl Into<Road>) -> Result<Declared<Self, N>> {
        Declared::new(Self::new(spec, road)?)
    }
}

impl Assembly {
    /// Degrees of freedom (half the state dimension).
    pub fn dof(&self) -> usize {
        self.dof_names.len()
    }
}

/// The error of a spec with `n > MAX_DOF` degrees of freedom.
pub(super) fn too_many_dof(n: usize) -> Error {
    bad(
        "bodies".into(),
        format!("{n} degrees of freedom; at most {MAX_DOF} are supported"),
    )
}

/// `n` degrees of freedom assembled as a vehicle of `states` states.
fn check_dimension(n: usize, states: usize) -> Result<()> {
    if n == 0 {
        return Err(bad("bodies".into(), "a vehicle needs at least one body"));
    }
    if n > MAX_DOF {
        return Err(too_many_dof(n));
    }
    if 2 * n != states {
        return Err(bad(
            "bodies".into(),
            format!(
                "this model has {n} degrees of freedom, so {} states; it was assembled as Vehicle::<{states}>",
                2 * n
            ),
        ));
    }
    Ok(())
}

/// Check `spec` completely and assemble it for the road input `road`: the degrees of
/// freedom, the tracks and their delays, every element's regimes and guards, the static
/// equilibrium under gravity, the numbering of modes and guards. An error names the first bad
/// field by its path (`elements[2].stiffness`).
pub fn assemble(spec: &VehicleSpec, road: impl Into<Road>) -> Result<Assembly> {
    let road: Road = road.into();
    let n = spec.dof();
    check_dimension(n, 2 * n)?;
    let omega = check_road(spec, &road)?;
    let described = spec;
    let (seated, seats) = with_seat_bodies(spec)?;
    let spec = seated.as_ref();
    let mut dofs = degrees_of_freedom(spec)?;
    for &(body, element) in &seats {
        // a seat's mass is set by the seat's field, not by a body the file does not have
        dofs.fields[dofs.body[body].0] = format!("elements[{element}].mass");
    }
    let (state_names, state_units) = state_names(&dofs.names);
    let tracks = tracks(spec, &road)?;
    let mut elements: Vec<Element> = Vec::new();
    for (i, e) in spec.elements.iter().enumerate() {
        let element = element(spec, &dofs, &elements, i, e)?;
        elements.push(element);
    }
    check_stiffness_ratio(&elements)?;
    check_rates(spec, &dofs, &elements)?;
    super::friction::check(&elements, &dofs.mass)?;
    let (relative, q_static) = static_equilibrium(spec, &dofs, &mut elements)?;
    let (modes, guards) = number_modes(&mut elements)?;
    let holders = (0..elements.len())
        .filter(|&i| {
            let e = &elements[i];
            e.kind == ElementKind::Friction || (e.hook.is_some() && e.clock.is_none())
        })
        .collect();
    let mut clocks: Vec<f64> = Vec::new();
    for hz in elements.iter().filter_map(|e| e.clock) {
        if !clocks.contains(&hz) {
            clocks.push(hz);
        }
    }
    Ok(Assembly {
        clocks,
        holders,
        relative,
        spec: described.clone(),
        bodies: spec.bodies.clone(),
        road,
        dof_names: dofs.names,
        state_names,
        state_units,
        mass: dofs.mass,
        elements,
        guards,
        tracks,
        omega,
        modes,
        q_static,
        body_dofs: dofs.body,
    })
}

/// The (body, element) index of each seat.
type Seats = Vec<(usize, usize)>;

/// `spec` with a body for every seat (of the seat's name and mass, heave only, after the
/// bodies of the file; this form is the assembly's own, its `dof()` is not the vehicle's),
/// and the (body, element) index of each seat. Errors name the seat's
/// fields: its name (which must not be a body's) and its mass.
fn with_seat_bodies(spec: &VehicleSpec) -> Result<(Cow<'_, VehicleSpec>, Seats)> {
    if spec.elements.iter().all(|e| e.kind != ElementKind::Seat) {
        return Ok((Cow::Borrowed(spec), Vec::new()));
    }
    let mut seated = spec.clone();
    let mut seats = Vec::new();
    for (i, e) in spec.elements.iter().enumerate() {
        if e.kind != ElementKind::Seat {
            continue;
        }
        let f = |name: &str| format!("elements[{i}].{name}");
        check_name(&f("name"), &e.name)?;
        if seated.bodies.iter().any(|b| b.name == e.name) {
            return Err(bad(
                f("name"),
                format!(
                    "`{}` names a body already: a seat's mass is a body of the seat's name",
                    e.name
                ),
            ));
        }
        let mass = finite_positive(f("mass"), e.mass, "the seated mass [kg]")?;
        seats.push((seated.bodies.len(), i));
        seated.bodies.push(BodySpec {
            name: e.name.clone(),
            mass,
            pitch_inertia: None,
            roll_inertia: None,
            points: Default::default(),
        });
    }
    Ok((Cow::Owned(seated), seats))
}

/// The degrees of freedom of a spec.
struct Dofs {
    /// `<body>.z`, `<body>.pitch`, `<body>.roll`.
    names: Vec<String>,
    /// Each one's mass or moment of inertia.
    mass: Vec<f64>,
    /// The field that sets each one's mass.
    fields: Vec<String>,
    /// Per body: its (heave, pitch, roll) indices.
    body: Vec<(usize, Option<usize>, Option<usize>)>,
}

/// Gravity and the road; the angular frequency of a harmonic road (0 for others).
fn check_road(spec: &VehicleSpec, road: &Road) -> Result<f64> {
    if !(spec.gravity.is_finite() && spec.gravity >= 0.0) {
        return Err(bad(
            "gravity".into(),
            format!("= {}: must be finite and >= 0 [m/s^2]", spec.gravity),
        ));
    }
    Ok(match road {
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
            2.0 * std::f64::consts::PI * h.freq_hz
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
            0.0
        }
    })
}

/// The degrees of freedom of the bodies, their masses, and the bodies' points checked.
fn degrees_of_freedom(spec: &VehicleSpec) -> Result<Dofs> {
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
    Ok(Dofs {
        names: dof_names,
        mass,
        fields: dof_fields,
        body: body_dofs,
    })
}

/// The state's names and units: the degrees of freedom, then their rates.
fn state_names(dof_names: &[String]) -> (Vec<String>, Vec<&'static str>) {
    let mut state_names: Vec<String> = dof_names.to_vec();
    let mut state_units: Vec<&'static str> = dof_names
        .iter()
        .map(|d| if d.ends_with(".z") { "m" } else { "rad" })
        .collect();
    for d in dof_names {
        let (b, k) = d.rsplit_once('.').expect("body.dof");
        state_names.push(match k {
            "z" => format!("{b}.vz"),
            k => format!("{b}.{k}_rate"),
        });
        state_units.push(if k == "z" { "m/s" } else { "rad/s" });
    }
    (state_names, state_units)
}

/// The speed, and each track's road input in time, delayed by its distance behind the front
/// track.
fn tracks(spec: &VehicleSpec, road: &Road) -> Result<Vec<TrackInput>> {
    if let Some(v) = spec.speed
        && !(v.is_finite() && v > 0.0 && v <= 1e4)
    {
        return Err(bad(
            "speed".into(),
            format!("= {v}: must be finite, > 0 and at most 1e4 m/s"),
        ));
    }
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
        // A track of a long profile is tens of milliseconds of work: a stop request
        // ([`crate::cancel`]) is honoured between tracks.
        crate::cancel::check()?;
        tracks.push(TrackInput::new(road, &t.name, t.phase, delay, spec.speed)?);
    }
    Ok(tracks)
}

/// Element `i` of `spec` (`e`), assembled: its deflection's row, road terms, regimes and
/// guards; `elements` are those above it (an anti-roll bar names two of them).
fn element(
    spec: &VehicleSpec,
    dofs: &Dofs,
    elements: &[Element],
    i: usize,
    e: &ElementSpec,
) -> Result<Element> {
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
        ("mass", e.mass.is_some()),
        ("stiffness", e.stiffness.is_some()),
        ("damping", e.damping.is_some()),
        ("slopes", e.slopes.is_some()),
        ("breakpoints", e.breakpoints.is_some()),
        ("table", e.table.is_some()),
        ("clearance", e.clearance.is_some()),
        ("stages", e.stages.is_some()),
        ("lift_off", e.lift_off.is_some()),
        ("force", e.force.is_some()),
        ("static_force", e.static_force.is_some()),
        ("c_on", e.c_on.is_some()),
        ("c_off", e.c_off.is_some()),
        ("sample_hz", e.sample_hz.is_some()),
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
    let (j, road_terms) = kinematics(spec, dofs, elements, i, e)?;
    if j.iter().all(|&v| v == 0.0) {
        return Err(bad(
            f("top"),
            "the element's deflection does not depend on any degree of freedom (both ends on the same point?)",
        ));
    }
    let hook = match e.kind {
        ElementKind::Skyhook | ElementKind::Groundhook => Some(hook_row(spec, dofs, i, e)?),
        _ => None,
    };
    let Regimes {
        laws,
        names,
        nominal,
        guards,
        watch,
        breakpoints,
    } = regimes(e, i)?;
    Ok(Element {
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
        hook,
        clock: e
            .sample_hz
            .filter(|_| e.kind.fields().contains(&"sample_hz")),
    })
}

/// The row `h` with `dz/dt = h . dq/dt` of a skyhook's hook point (`top`) or a groundhook's
/// (`bottom`, which it must have: the ground does not move).
fn hook_row(spec: &VehicleSpec, dofs: &Dofs, i: usize, e: &ElementSpec) -> Result<DVector<f64>> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let (field, point) = if e.kind == ElementKind::Skyhook {
        ("top", &e.top)
    } else {
        ("bottom", &e.bottom)
    };
    let Some(point) = point else {
        return Err(bad(
            f(field),
            format!(
                "required: the {} point whose absolute velocity switches the damper, `<body>` or `<body>.<point>`",
                if field == "top" { "body" } else { "wheel" }
            ),
        ));
    };
    point_row(&spec.bodies, &dofs.body, f(field), point)
}

/// `(track, s)` pairs: a deflection gains `s` times each track's height.
type RoadTerms = Vec<(usize, f64)>;

/// Element `i`'s deflection as `j . q` plus its road terms `(track, sign)`: between two body
/// points (`top`, `bottom`), a point and the road, or for an anti-roll bar the difference of
/// the `left` and `right` elements' (among `elements`, those above it).
fn kinematics(
    spec: &VehicleSpec,
    dofs: &Dofs,
    elements: &[Element],
    i: usize,
    e: &ElementSpec,
) -> Result<(DVector<f64>, RoadTerms)> {
    let point = |field: String, r: &str| point_row(&spec.bodies, &dofs.body, field, r);
    let f = |name: &str| format!("elements[{i}].{name}");
    if e.kind == ElementKind::AntiRollBar {
        let side = |field: &str, r: &Option<String>| -> Result<&Element> {
            let Some(r) = r else {
                return Err(bad(
                    f(field),
                    "required: the name of an element defined above",
                ));
            };
            elements
                .iter()
                .find(|o| &o.name == r)
                .ok_or_else(|| bad(f(field), format!("no element named `{r}` above this one")))
        };
        let (l, r) = (side("left", &e.left)?, side("right", &e.right)?);
        let mut road = l.road.clone();
        road.extend(r.road.iter().map(|&(t, s)| (t, -s)));
        Ok((&l.j - &r.j, road))
    } else {
        // a seat's top is its own mass, the body of its name
        let top = if e.kind == ElementKind::Seat {
            Some(&e.name)
        } else {
            e.top.as_ref()
        };
        let Some(top) = top else {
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
        Ok((j, road))
    }
}

/// Stiffnesses so far apart that f64 cannot hold them in one state-space matrix: the soft
/// element's rate is a small difference of the stiff one's entries.
fn check_stiffness_ratio(elements: &[Element]) -> Result<()> {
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
    Ok(())
}

/// Time scales no integrator can follow (a mass in grams typed as kilograms is fine; a
/// denormal mass is not): refused here, naming the mass, not mid-run naming a mode.
fn check_rates(spec: &VehicleSpec, dofs: &Dofs, elements: &[Element]) -> Result<()> {
    let (mass, dof_names, dof_fields) = (&dofs.mass, &dofs.names, &dofs.fields);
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
    Ok(())
}

/// Static equilibrium under gravity, all elements nominal: `P^T K P r = P^T g` in the stiff
/// elements' relative coordinates (`q = P r`, each element's deflection `w . r` with
/// `w = P^T j`), so that a stiff element's static deflection is not a difference of two
/// nearly equal displacements; `P = I` without stiff elements. Sets each element's static
/// force and a tyre's static compression; returns the relative coordinates and the static
/// displacements.
fn static_equilibrium(
    spec: &VehicleSpec,
    dofs: &Dofs,
    elements: &mut [Element],
) -> Result<(Option<relative::Relative>, Vec<f64>)> {
    let n = dofs.names.len();
    let (mass, dof_names) = (&dofs.mass, &dofs.names);
    let relative = relative::Relative::of(elements, mass);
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
            ElementKind::Spring | ElementKind::AntiRollBar | ElementKind::Tyre | ElementKind::Seat
        ) {
            e.laws[0].f = e.f0;
        }
    }
    Ok((relative, q_static.iter().copied().collect()))
}

/// Mixed-radix mode numbering and global guard ids: the number of modes, and each guard's
/// (element, local guard).
fn number_modes(elements: &mut [Element]) -> Result<(usize, Vec<(usize, usize)>)> {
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
            if modes > crate::model::declared::MAX_DECLARED_MODES {
                return Err(bad(
                    "elements".into(),
                    format!(
                        "the elements' regimes combine into more than {} modes",
                        crate::model::declared::MAX_DECLARED_MODES
                    ),
                ));
            }
        }
    }
    Ok((modes, guards))
}
