//! The models shipped with jounce, as [`VehicleSpec`]s (`jounce preset NAME` prints each as
//! a model file).
//!
//! | name | what | degrees of freedom |
//! |---|---|---|
//! | `paper` | the paper's quarter car on elements: tyre (k1, c1, always in contact), spring k2, asymmetric damper (c- = 515, c+ = 2750 N s/m), no gravity; displacements in units of the road amplitude | 2 |
//! | `quarter-car-stops` | SI quarter car: four-slope damper, bump and rebound stops, a tyre that lifts off | 2 |
//! | `half-car` | heave and pitch of the body on two corners with asymmetric dampers; rear road delayed by the wheelbase | 4 |
//! | `full-car` | heave, pitch and roll on four corners with anti-roll bars; right track a quarter period ahead | 7 |
//! | `half-car-seat` | `half-car` with a seat (80 kg on a 60 kN/m, 900 N s/m cushion) 0.3 m ahead of the centre of mass; ride metrics at the seat | 5 |
//! | `quarter-car-friction` | `quarter-car-stops` with 150 N of Coulomb friction (static 150 N) between body and wheel, beside the damper | 2 |
//! | `quarter-car-skyhook` | `quarter-car-stops` with its damper an on-off skyhook (c_on 4000, c_off 600 N s/m; continuous-time controller) | 2 |
//! | `quarter-car-skyhook-100hz` | `quarter-car-skyhook` with the controller sampled at 100 Hz (zero-order hold) | 2 |

use std::collections::BTreeMap;

use super::spec::{BodySpec, ElementKind, ElementSpec, STANDARD_GRAVITY, TrackSpec, VehicleSpec};
use crate::error::{Error, Result};
use crate::model::QuarterCarParams;

/// The names of the presets, in order.
pub const NAMES: [&str; 8] = [
    "paper",
    "quarter-car-stops",
    "half-car",
    "full-car",
    "half-car-seat",
    "quarter-car-friction",
    "quarter-car-skyhook",
    "quarter-car-skyhook-100hz",
];

/// A one-line description of each preset (same order as [`NAMES`]).
pub const DESCRIPTIONS: [&str; 8] = [
    "the paper's asymmetric-damper quarter car on elements (units of the road amplitude, no gravity)",
    "SI quarter car with a four-slope damper, bump and rebound stops and tyre lift-off",
    "half car (heave, pitch) with asymmetric dampers, rear road delayed by (a + b) / V",
    "full car (heave, pitch, roll) with anti-roll bars, right track a quarter period ahead",
    "half car with a seat (80 kg on a 60 kN/m, 900 N s/m cushion) 0.3 m ahead of the centre of mass",
    "quarter-car-stops with 150 N of Coulomb friction (static 150 N) between body and wheel",
    "quarter-car-stops with its damper an on-off skyhook (c_on 4000, c_off 600 N s/m)",
    "quarter-car-skyhook with its controller sampled at 100 Hz (zero-order hold)",
];

/// The preset named `name`.
pub fn preset(name: &str) -> Result<VehicleSpec> {
    match name {
        "paper" => Ok(paper(&QuarterCarParams::paper())),
        "quarter-car-stops" => Ok(quarter_car_stops()),
        "half-car" => Ok(half_car()),
        "full-car" => Ok(full_car()),
        "half-car-seat" => Ok(half_car_seat()),
        "quarter-car-friction" => Ok(quarter_car_friction()),
        "quarter-car-skyhook" => Ok(quarter_car_skyhook()),
        "quarter-car-skyhook-100hz" => Ok(quarter_car_skyhook_100hz()),
        _ => Err(Error::InvalidOption {
            name: "preset",
            value: crate::error::clip(name),
            why: "unknown model preset; known: paper, quarter-car-stops, half-car, full-car, half-car-seat, quarter-car-friction, quarter-car-skyhook, quarter-car-skyhook-100hz",
        }),
    }
}

fn body(name: &str, mass: f64) -> BodySpec {
    BodySpec {
        name: name.into(),
        mass,
        pitch_inertia: None,
        roll_inertia: None,
        points: BTreeMap::new(),
    }
}

fn track(name: &str, x: f64, phase: f64) -> TrackSpec {
    TrackSpec {
        name: name.into(),
        x,
        phase,
    }
}

fn asymmetric_damper(
    name: &str,
    top: &str,
    bottom: &str,
    compression: f64,
    rebound: f64,
) -> ElementSpec {
    let mut d = ElementSpec::new(name, ElementKind::Damper).between(top, Some(bottom));
    d.slopes = Some(vec![compression, rebound]);
    d.breakpoints = Some(vec![0.0]);
    d
}

fn tyre(name: &str, wheel: &str, road: &str, k: f64, lift_off: bool) -> ElementSpec {
    let mut t = ElementSpec::new(name, ElementKind::Tyre)
        .between(wheel, None)
        .on_road(road)
        .stiffness(k);
    t.lift_off = Some(lift_off);
    t
}

/// The paper's quarter car with parameters `p`, on elements: the state is (wheel.z, body.z,
/// wheel.vz, body.vz), absolute displacements in units of the road amplitude; the paper's
/// `y1 = wheel.z - road`, `y2 = body.z - wheel.z`.
pub fn paper(p: &QuarterCarParams) -> VehicleSpec {
    VehicleSpec {
        name: "paper".into(),
        description: "the asymmetric-damper quarter car of the paper: m1 wheel, m2 body, tyre k1 c1, spring k2, damper c- / c+; displacements in units of the road amplitude".into(),
        gravity: 0.0,
        speed: None,
        bodies: vec![body("wheel", p.m1), body("body", p.m2)],
        tracks: vec![track("road", 0.0, 0.0)],
        elements: vec![
            {
                let mut t = tyre("tyre", "wheel", "road", p.k1, false);
                t.damping = Some(p.c1);
                t
            },
            ElementSpec::new("spring", ElementKind::Spring)
                .between("body", Some("wheel"))
                .stiffness(p.k2),
            asymmetric_damper("damper", "body", "wheel", p.c2_compression, p.c2_rebound),
        ],
    }
}

/// The SI quarter car with a four-slope damper, bump and rebound stops and tyre lift-off.
pub fn quarter_car_stops() -> VehicleSpec {
    let mut damper = ElementSpec::new("damper", ElementKind::Damper).between("body", Some("wheel"));
    damper.slopes = Some(vec![600.0, 1800.0, 4500.0, 1500.0]);
    damper.breakpoints = Some(vec![-0.1, 0.0, 0.15]);
    let stop = |name: &str, kind, clearance| {
        let mut s = ElementSpec::new(name, kind)
            .between("body", Some("wheel"))
            .stiffness(250e3);
        s.clearance = Some(clearance);
        s
    };
    VehicleSpec {
        name: "quarter-car-stops".into(),
        description: "SI quarter car: sprung 400 kg, unsprung 45 kg, spring 22 kN/m, four-slope damper, bump stop at 0.06 m compression, rebound stop at 0.09 m extension (250 kN/m each), tyre 190 kN/m with lift-off".into(),
        gravity: STANDARD_GRAVITY,
        speed: None,
        bodies: vec![body("body", 400.0), body("wheel", 45.0)],
        tracks: vec![track("road", 0.0, 0.0)],
        elements: vec![
            ElementSpec::new("spring", ElementKind::Spring)
                .between("body", Some("wheel"))
                .stiffness(22e3),
            damper,
            stop("bump_stop", ElementKind::BumpStop, 0.06),
            stop("rebound_stop", ElementKind::ReboundStop, 0.09),
            tyre("tyre", "wheel", "road", 190e3, true),
        ],
    }
}

/// Half-car geometry: distance of the front axle ahead of the centre of mass \[m\].
pub const A_FRONT: f64 = 1.3;
/// Half-car geometry: distance of the rear axle behind the centre of mass \[m\].
pub const B_REAR: f64 = 1.5;
/// Forward speed of the half and full cars \[m/s\].
pub const SPEED: f64 = 20.0;

/// The half car (heave and pitch of the body; front and rear unsprung masses).
pub fn half_car() -> VehicleSpec {
    let mut b = body("body", 690.0);
    b.pitch_inertia = Some(1222.0);
    b.points.insert("front".into(), [A_FRONT, 0.0]);
    b.points.insert("rear".into(), [-B_REAR, 0.0]);
    let corner = |end: &str, k: f64, cc: f64, cr: f64| {
        let wheel = format!("{end}_wheel");
        vec![
            ElementSpec::new(&format!("{end}_spring"), ElementKind::Spring)
                .between(&format!("body.{end}"), Some(&wheel))
                .stiffness(k),
            asymmetric_damper(
                &format!("{end}_damper"),
                &format!("body.{end}"),
                &wheel,
                cc,
                cr,
            ),
            tyre(&format!("{end}_tyre"), &wheel, end, 200e3, false),
        ]
    };
    let mut elements = corner("front", 28e3, 1200.0, 3000.0);
    elements.extend(corner("rear", 24e3, 1000.0, 2600.0));
    VehicleSpec {
        name: "half-car".into(),
        description: "half car: body 690 kg, pitch inertia 1222 kg m^2, a = 1.3 m, b = 1.5 m; front wheel 40 kg, spring 28 kN/m, damper 1200/3000 N s/m; rear wheel 45 kg, spring 24 kN/m, damper 1000/2600 N s/m; tyres 200 kN/m in contact; V = 20 m/s".into(),
        gravity: STANDARD_GRAVITY,
        speed: Some(SPEED),
        bodies: vec![b, body("front_wheel", 40.0), body("rear_wheel", 45.0)],
        tracks: vec![track("front", A_FRONT, 0.0), track("rear", -B_REAR, 0.0)],
        elements,
    }
}

/// Where the seat of `half-car-seat` stands: this far ahead of the centre of mass \[m\].
pub const SEAT_X: f64 = 0.3;

/// The half car with a seat: 80 kg (occupant and cushion frame) on a cushion of 60 kN/m and
/// 900 N s/m standing on the body [`SEAT_X`] ahead of the centre of mass.
pub fn half_car_seat() -> VehicleSpec {
    let mut spec = half_car();
    spec.name = "half-car-seat".into();
    spec.description = format!(
        "{}; seat 80 kg on a cushion of 60 kN/m and 900 N s/m, 0.3 m ahead of the centre of mass (ride metrics at the seat)",
        spec.description
    );
    spec.bodies[0].points.insert("seat".into(), [SEAT_X, 0.0]);
    let mut seat = ElementSpec::new("seat", ElementKind::Seat)
        .stiffness(60e3)
        .damping(900.0);
    seat.bottom = Some("body.seat".into());
    seat.mass = Some(80.0);
    spec.elements.push(seat);
    spec
}

/// The friction of `quarter-car-friction`, kinetic and static \[N\].
pub const STRUT_FRICTION: f64 = 150.0;

/// `quarter-car-stops` with Coulomb friction of [`STRUT_FRICTION`] (static the same, by default) between
/// body and wheel, beside the damper: a strut's seal and bushing friction.
pub fn quarter_car_friction() -> VehicleSpec {
    let mut spec = quarter_car_stops();
    spec.name = "quarter-car-friction".into();
    spec.description = format!(
        "{}; Coulomb friction 150 N (static 150 N) between body and wheel",
        spec.description
    );
    let mut friction =
        ElementSpec::new("strut_friction", ElementKind::Friction).between("body", Some("wheel"));
    // static friction equal to the kinetic (the default), so that a sweep of `force` moves both
    friction.force = Some(STRUT_FRICTION);
    spec.elements.push(friction);
    spec
}

/// The damping of `quarter-car-skyhook`'s damper while on and off \[N s/m\].
pub const SKYHOOK_DAMPING: (f64, f64) = (4000.0, 600.0);

/// `quarter-car-stops` with its damper replaced by an on-off skyhook of [`SKYHOOK_DAMPING`]
/// (a continuous-time controller): on while the body's velocity and the extension rate have
/// the same sign.
pub fn quarter_car_skyhook() -> VehicleSpec {
    let mut spec = quarter_car_stops();
    spec.name = "quarter-car-skyhook".into();
    spec.description = spec.description.replace(
        "four-slope damper",
        "on-off skyhook damper (c_on 4000 N s/m while the body's velocity and the extension rate have one sign, c_off 600 N s/m otherwise)",
    );
    let mut hook = ElementSpec::new("damper", ElementKind::Skyhook).between("body", Some("wheel"));
    hook.c_on = Some(SKYHOOK_DAMPING.0);
    hook.c_off = Some(SKYHOOK_DAMPING.1);
    spec.elements[1] = hook;
    spec
}

/// The sample rate of `quarter-car-skyhook-100hz`'s controller \[Hz\].
pub const SKYHOOK_SAMPLE_HZ: f64 = 100.0;

/// `quarter-car-skyhook` with its controller sampled at [`SKYHOOK_SAMPLE_HZ`]: the setting is
/// decided from the state at every 10 ms and held until the next sample.
pub fn quarter_car_skyhook_100hz() -> VehicleSpec {
    let mut spec = quarter_car_skyhook();
    spec.name = "quarter-car-skyhook-100hz".into();
    spec.description = format!(
        "{}; the skyhook's controller sampled at 100 Hz (the setting decided every 10 ms and held)",
        spec.description
    );
    spec.elements[1].sample_hz = Some(SKYHOOK_SAMPLE_HZ);
    spec
}

/// Full-car half-track, front and rear \[m\].
pub const HALF_TRACK: f64 = 0.76;

/// The full car (heave, pitch and roll of the body; four unsprung masses; anti-roll bars).
pub fn full_car() -> VehicleSpec {
    let mut b = body("body", 1380.0);
    b.pitch_inertia = Some(2440.0);
    b.roll_inertia = Some(380.0);
    let corners = [
        (
            "front_left",
            A_FRONT,
            HALF_TRACK,
            40.0,
            28e3,
            1200.0,
            3000.0,
        ),
        (
            "front_right",
            A_FRONT,
            -HALF_TRACK,
            40.0,
            28e3,
            1200.0,
            3000.0,
        ),
        ("rear_left", -B_REAR, HALF_TRACK, 45.0, 24e3, 1000.0, 2600.0),
        (
            "rear_right",
            -B_REAR,
            -HALF_TRACK,
            45.0,
            24e3,
            1000.0,
            2600.0,
        ),
    ];
    let mut bodies = vec![];
    let mut elements = vec![];
    let mut tracks = vec![];
    for (c, x, y, m, k, cc, cr) in corners {
        b.points.insert(c.into(), [x, y]);
        let wheel = format!("{c}_wheel");
        bodies.push(body(&wheel, m));
        let top = format!("body.{c}");
        elements.push(
            ElementSpec::new(&format!("{c}_spring"), ElementKind::Spring)
                .between(&top, Some(&wheel))
                .stiffness(k),
        );
        elements.push(asymmetric_damper(
            &format!("{c}_damper"),
            &top,
            &wheel,
            cc,
            cr,
        ));
        elements.push(tyre(&format!("{c}_tyre"), &wheel, c, 200e3, false));
        let phase = if y > 0.0 {
            0.0
        } else {
            std::f64::consts::FRAC_PI_2
        };
        tracks.push(track(c, x, phase));
    }
    for (end, k) in [("front", 8e3), ("rear", 5e3)] {
        let mut arb = ElementSpec::new(&format!("{end}_anti_roll_bar"), ElementKind::AntiRollBar)
            .stiffness(k);
        arb.left = Some(format!("{end}_left_spring"));
        arb.right = Some(format!("{end}_right_spring"));
        elements.push(arb);
    }
    bodies.insert(0, b);
    VehicleSpec {
        name: "full-car".into(),
        description: "full car: body 1380 kg, pitch 2440 kg m^2, roll 380 kg m^2, a = 1.3 m, b = 1.5 m, half-track 0.76 m; corners as the half car; anti-roll bars 8 kN/m front, 5 kN/m rear; right track A sin(2 pi f t + pi/2); V = 20 m/s".into(),
        gravity: STANDARD_GRAVITY,
        speed: Some(SPEED),
        bodies,
        tracks,
        elements,
    }
}
