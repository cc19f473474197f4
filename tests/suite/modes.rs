//! `modes` against closed forms: the undamped two-mass quarter car (its characteristic
//! quartic), a body on two tyres (the textbook bounce/pitch pair from `det(K - w^2 M) = 0`),
//! a damped single degree of freedom, and the free-free car in the air (a rigid-body mode and
//! the relative mode of the reduced mass); and the choice of regimes.

use jounce::analysis::modes::{ModeKind, VibrationMode};
use jounce::error::Spelling;
use jounce::model::vehicle::file::parse_model;
use jounce::study::ModelSource;
use jounce::study::modes::{ModesReport, modes};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

fn report(toml: &str, regime: &str) -> ModesReport {
    let spec = parse_model(toml, false).unwrap();
    modes(&ModelSource::from(spec), regime).unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

fn share(m: &VibrationMode, dof: &str) -> (f64, f64, f64) {
    let s = m.shape.iter().find(|s| s.dof == dof).unwrap();
    (s.amplitude, s.phase_deg, s.energy)
}

const QUARTER: &str = r#"
name = "undamped-quarter"
[[bodies]]
name = "body"
mass = 400.0
[[bodies]]
name = "wheel"
mass = 45.0
[[tracks]]
name = "road"
[[elements]]
name = "spring"
type = "spring"
top = "body"
bottom = "wheel"
stiffness = 22000.0
[[elements]]
name = "tyre"
type = "tyre"
top = "wheel"
road = "road"
stiffness = 190000.0
lift_off = false
"#;

#[test]
fn an_undamped_quarter_car_has_the_roots_of_its_characteristic_quartic() {
    let (mb, mw, k, kt) = (400.0f64, 45.0f64, 22000.0f64, 190000.0f64);
    // mb mw w^4 - (mb (k + kt) + mw k) w^2 + k kt = 0
    let (a, b, c) = (mb * mw, -(mb * (k + kt) + mw * k), k * kt);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let w2 = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)];
    let r = report(QUARTER, "rest");
    assert_eq!(r.regimes.len(), 1);
    let modes = &r.regimes[0].modes;
    assert_eq!(modes.len(), 2);
    for (m, &w2) in modes.iter().zip(&w2) {
        assert_eq!(m.kind, ModeKind::Oscillatory);
        assert!(close(m.undamped_hz, w2.sqrt() / TWO_PI, 1e-12), "{m:?}");
        assert!(close(m.damped_hz, w2.sqrt() / TWO_PI, 1e-12), "{m:?}");
        assert!(m.damping_ratio.unwrap().abs() < 1e-12, "{m:?}");
        // The body's row: (k - mb w^2) zb = k zw.
        let ratio = (k - mb * w2) / k;
        let (amp_w, phase_w, _) = share(m, "wheel.z");
        let (amp_b, _, _) = share(m, "body.z");
        if m.label == "heave" {
            assert!(close(amp_w / amp_b, ratio.abs(), 1e-9), "{m:?}");
            assert!(phase_w.abs() < 1e-6, "{m:?}");
        } else {
            assert_eq!(m.label, "wheel hop");
            assert!(close(amp_b / amp_w, 1.0 / ratio.abs(), 1e-9), "{m:?}");
        }
        // The energy shares from the closed-form shape.
        let e_b = mb;
        let e_w = mw * ratio * ratio;
        let (_, _, share_b) = share(m, "body.z");
        assert!(close(share_b, e_b / (e_b + e_w), 1e-9), "{m:?}");
    }
    assert_eq!(modes[0].label, "heave");
    assert_eq!(modes[1].label, "wheel hop");
}

#[test]
fn a_body_on_two_tyres_has_the_textbook_bounce_and_pitch_frequencies() {
    let (m, i, a, b, kf, kr) = (690.0f64, 1222.0f64, 1.3f64, 1.5f64, 20000.0f64, 26000.0f64);
    let toml = format!(
        r#"
name = "bounce-pitch"
speed = 20.0
[[bodies]]
name = "body"
mass = {m:?}
pitch_inertia = {i:?}
[bodies.points]
front = [{a:?}, 0.0]
rear = [-{b:?}, 0.0]
[[tracks]]
name = "front"
x = {a:?}
[[tracks]]
name = "rear"
x = -{b:?}
[[elements]]
name = "front_tyre"
type = "tyre"
top = "body.front"
road = "front"
stiffness = {kf:?}
lift_off = false
[[elements]]
name = "rear_tyre"
type = "tyre"
top = "body.rear"
road = "rear"
stiffness = {kr:?}
lift_off = false
"#
    );
    // K = [[kf + kr, kf a - kr b], [kf a - kr b, kf a^2 + kr b^2]], M = diag(m, I).
    let (k11, k12, k22) = (kf + kr, kf * a - kr * b, kf * a * a + kr * b * b);
    let (qa, qb, qc) = (m * i, -(m * k22 + i * k11), k11 * k22 - k12 * k12);
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let w2 = [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)];
    let r = report(&toml, "rest");
    let modes = &r.regimes[0].modes;
    assert_eq!(modes.len(), 2);
    for (md, &w2) in modes.iter().zip(&w2) {
        assert!(close(md.undamped_hz, w2.sqrt() / TWO_PI, 1e-12), "{md:?}");
        // (k11 - m w^2) z + k12 theta = 0 (whatever the sign convention of pitch, the ratio's
        // magnitude and the energy shares are the same).
        let theta_per_z = -(k11 - m * w2) / k12;
        let (e_z, e_p) = (m, i * theta_per_z * theta_per_z);
        let (_, _, share_z) = share(md, "body.z");
        assert!(close(share_z, e_z / (e_z + e_p), 1e-9), "{md:?}");
        let expected = if e_z > e_p { "heave" } else { "pitch" };
        let coupled = e_z.min(e_p) / (e_z + e_p) >= 0.3;
        if coupled {
            assert!(md.label.contains('+'), "{md:?}");
        } else {
            assert_eq!(md.label, expected, "{md:?}");
        }
    }
}

#[test]
fn a_damped_single_degree_of_freedom_has_its_closed_form_frequency_and_damping_ratio() {
    let (m, k, c) = (400.0f64, 190000.0f64, 3000.0f64);
    let toml = format!(
        r#"
name = "sdof"
[[bodies]]
name = "body"
mass = {m:?}
[[tracks]]
name = "road"
[[elements]]
name = "tyre"
type = "tyre"
top = "body"
road = "road"
stiffness = {k:?}
damping = {c:?}
lift_off = false
"#
    );
    let r = report(&toml, "nominal");
    let md = &r.regimes[0].modes[0];
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    assert_eq!(md.kind, ModeKind::Oscillatory);
    assert!(close(md.undamped_hz, wn / TWO_PI, 1e-12), "{md:?}");
    assert!(close(md.damping_ratio.unwrap(), zeta, 1e-12), "{md:?}");
    assert!(
        close(
            md.damped_hz,
            wn * (1.0 - zeta * zeta).sqrt() / TWO_PI,
            1e-12
        ),
        "{md:?}"
    );
    assert!(close(md.eigenvalue.0, -zeta * wn, 1e-12), "{md:?}");
    assert_eq!(md.label, "heave");
}

#[test]
fn the_regimes_at_rest_all_of_them_or_those_named() {
    let rest = modes(&ModelSource::preset("quarter-car-stops").unwrap(), "rest").unwrap();
    // The damper sits at zero velocity on its zero breakpoint: either neighbouring regime.
    let names: Vec<&str> = rest.regimes.iter().map(|r| r.regime.as_str()).collect();
    assert_eq!(
        names,
        [
            "damper=rebound1 bump_stop=free rebound_stop=free tyre=contact",
            "damper=compression1 bump_stop=free rebound_stop=free tyre=contact"
        ]
    );
    assert!(rest.regimes[0].nominal && !rest.regimes[1].nominal);
    let all = modes(&ModelSource::preset("quarter-car-stops").unwrap(), "all").unwrap();
    assert_eq!((all.regime_count, all.regimes.len()), (4 * 2 * 2 * 2, 32));
    assert_eq!(all.regimes[0], rest.regimes[0]);
    for bad in ["tyre=flying", "wheel=contact", "damper"] {
        let e = modes(&ModelSource::preset("quarter-car-stops").unwrap(), bad).unwrap_err();
        // The error names the option; each front end spells it its own way.
        assert!(e.to_string().contains("`regime`"), "{bad}: {e}");
        assert!(
            e.render(Spelling::Flag).contains("`--regime`"),
            "{bad}: {e}"
        );
        assert!(
            e.render(Spelling::Keyword).contains("`regime`"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn the_car_in_the_air_has_a_rigid_mode_and_the_reduced_mass_on_the_suspension() {
    // Wheel off the ground: body and wheel move together freely (a double zero eigenvalue,
    // one rigid-body mode), and against each other as the reduced mass mu on the spring and
    // the damper's rebound1 slope: mu s^2 + c s + k = 0, overdamped at c = 4500 N s/m
    // (damping ratio 2.4), and underdamped at the compression1 slope of 1800 N s/m.
    let (mb, mw, k) = (400.0f64, 45.0f64, 22000.0f64);
    let mu = mb * mw / (mb + mw);
    let car = ModelSource::preset("quarter-car-stops").unwrap();
    let r = modes(&car, "tyre=airborne").unwrap();
    let ms = &r.regimes[0].modes;
    assert_eq!(ms.len(), 3, "{ms:?}");
    assert_eq!(ms[0].kind, ModeKind::Rigid);
    assert!(ms[1..].iter().all(|m| m.kind == ModeKind::Overdamped));
    let (s1, s2) = (ms[1].eigenvalue.0, ms[2].eigenvalue.0);
    assert!(close(s1 * s2, k / mu, 1e-12), "{ms:?}");
    assert!(close(s1 + s2, -4500.0 / mu, 1e-12), "{ms:?}");
    let r = modes(&car, "tyre=airborne,damper=compression1").unwrap();
    let ms = &r.regimes[0].modes;
    assert_eq!(ms.len(), 2, "{ms:?}");
    assert_eq!(ms[0].kind, ModeKind::Rigid);
    let wn = (k / mu).sqrt();
    let zeta = 1800.0 / (2.0 * (k * mu).sqrt());
    assert!(close(ms[1].undamped_hz, wn / TWO_PI, 1e-12), "{:?}", ms[1]);
    assert!(
        close(ms[1].damping_ratio.unwrap(), zeta, 1e-12),
        "{:?}",
        ms[1]
    );
    // The relative mode: the two bodies in antiphase, momentum zero (mb zb + mw zw = 0).
    let (amp_b, phase_b, _) = share(&ms[1], "body.z");
    assert!(close(amp_b, mw / mb, 1e-9), "{:?}", ms[1]);
    assert!((phase_b.abs() - 180.0).abs() < 1e-6, "{:?}", ms[1]);
    // The rigid mode: both bodies alike.
    let (amp_w, phase_w, _) = share(&ms[0], "wheel.z");
    assert!(
        close(amp_w, 1.0, 1e-6) && phase_w.abs() < 1e-6,
        "{:?}",
        ms[0]
    );
}

/// A mode shape's phase is given only for a part above rounding: in the symmetric full car's
/// heave and pitch modes the roll is 1e-16 to 1e-15 of the dominant part, and in its roll mode
/// heave and pitch are; those phases are NaN (`null` in JSON), where they were -20 degrees and
/// the like. Every part above 1e-6 has its phase, and the left and right wheels of the heave
/// mode move in phase (the car is symmetric), as do their amplitudes.
#[test]
fn a_mode_shapes_phase_is_nan_where_its_part_is_rounding() {
    let r = modes(&ModelSource::preset("full-car").unwrap(), "nominal").unwrap();
    let m = &r.regimes[0].modes;
    let label = |l: &str| m.iter().find(|x| x.label == l).unwrap();
    for (mode, zero) in [
        ("heave", vec!["body.roll"]),
        ("pitch", vec!["body.roll"]),
        ("roll", vec!["body.z", "body.pitch"]),
    ] {
        let mode = label(mode);
        for s in &mode.shape {
            if zero.contains(&s.dof.as_str()) {
                assert!(s.amplitude < 1e-12, "{}: {s:?}", mode.label);
                assert!(s.phase_deg.is_nan(), "{}: {s:?}", mode.label);
            } else {
                assert!(s.amplitude > 1e-6, "{}: {s:?}", mode.label);
                assert!(s.phase_deg.is_finite(), "{}: {s:?}", mode.label);
            }
        }
    }
    let heave = label("heave");
    let (left, right) = (
        share(heave, "front_left_wheel.z"),
        share(heave, "front_right_wheel.z"),
    );
    assert!(
        close(left.0, right.0, 1e-12) && (left.1 - right.1).abs() < 1e-9,
        "{left:?} {right:?}"
    );
    let json = serde_json::to_value(&r).unwrap();
    assert!(json.to_string().contains("\"phase_deg\":null"));
}
