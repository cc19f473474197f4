//! Ride inputs and metrics against published references: the ISO 2631-1 weightings against
//! the standard's tabulated factors, ISO 8608 roads against their closed-form variance.

use jounce::analysis::weighting::{Weighting, third_octave_bands};
use jounce::model::iso8608::{HarmonicProfile, Iso8608Class};

/// ISO 2631-1:1997 Table 3: the principal weightings Wk and Wd, factors x 1000, at the
/// one-third-octave bands 0.1 .. 400 Hz (in the order of `third_octave_bands`). Wk at 6.3 Hz
/// (1.054) agrees with ISO 8041-1 Table B.8. Wd at 10 Hz is 202: in that band Wd falls as 1/f,
/// so it lies between its neighbours 253 x 8/10 and 161 x 12.5/10.
const WK_X1000: [f64; 37] = [
    31.2, 48.6, 79.0, 121.0, 182.0, 263.0, 352.0, 418.0, 459.0, 477.0, 482.0, 484.0, 494.0, 531.0,
    631.0, 804.0, 967.0, 1039.0, 1054.0, 1036.0, 988.0, 902.0, 768.0, 636.0, 513.0, 405.0, 314.0,
    246.0, 186.0, 132.0, 88.7, 54.0, 28.5, 15.2, 7.9, 3.98, 1.95,
];
const WD_X1000: [f64; 37] = [
    62.4, 97.3, 158.0, 243.0, 365.0, 530.0, 713.0, 853.0, 944.0, 992.0, 1011.0, 1008.0, 968.0,
    890.0, 776.0, 642.0, 512.0, 409.0, 323.0, 253.0, 202.0, 161.0, 125.0, 100.0, 80.0, 63.2, 49.4,
    38.8, 29.5, 21.1, 14.1, 8.63, 4.55, 2.43, 1.26, 0.64, 0.31,
];

#[test]
fn weightings_match_the_standards_table() {
    let bands = third_octave_bands();
    for (w, table) in [(Weighting::Wk, WK_X1000), (Weighting::Wd, WD_X1000)] {
        let mut worst: f64 = 0.0;
        for ((nominal, _exact), want) in bands.iter().zip(table) {
            // The table is computed at the nominal band frequencies (at the exact centres
            // 10^(n/10) several entries differ by 1-3 %): three significant figures, two
            // below 1; the weighting must reproduce every entry to that rounding, far inside
            // the standard's own filter tolerance.
            let got = 1000.0 * w.magnitude(*nominal);
            let rel = (got - want).abs() / want;
            worst = worst.max(rel);
            let tol = if want >= 1.0 { 5e-3 } else { 2e-2 };
            assert!(rel < tol, "{w:?} at {nominal} Hz: {got:.4} vs table {want}");
        }
        println!("{w:?}: worst relative difference from the table {worst:.2e}");
    }
}

/// ISO 8041-1:2017 Table B.4: the design-goal factors of the rotational weighting We at the
/// exact one-third-octave centres `10^(n/10)` Hz, n = -10 .. 26, to four significant figures
/// (ISO 2631-1 Table 3's We column is the same weighting rounded to three at the nominal
/// frequencies).
const WE_B4: [f64; 37] = [
    0.06252, 0.09893, 0.156, 0.2435, 0.3715, 0.5394, 0.7198, 0.8635, 0.9389, 0.9423, 0.8798,
    0.7683, 0.6372, 0.5127, 0.407, 0.3218, 0.2543, 0.2012, 0.1594, 0.1263, 0.1002, 0.07954,
    0.06314, 0.05011, 0.03975, 0.03147, 0.02481, 0.01935, 0.01473, 0.01065, 0.007071, 0.004239,
    0.002334, 0.001221, 0.0006232, 0.0003147, 0.0001582,
];

#[test]
fn the_rotational_weighting_matches_iso_8041_table_b4() {
    let mut worst: f64 = 0.0;
    for (i, want) in WE_B4.iter().enumerate() {
        let f = 10f64.powf((i as f64 - 10.0) / 10.0);
        let got = Weighting::We.magnitude(f);
        // four significant figures: within half a unit of the fourth
        let rel = (got - want).abs() / want;
        worst = worst.max(rel);
        assert!(rel < 6e-4, "We at {f:.4} Hz: {got:.5} vs table {want}");
    }
    println!("We: worst relative difference from ISO 8041-1 Table B.4 {worst:.2e}");
}

#[test]
fn state_space_sections_realise_the_transfer_function() {
    for w in [Weighting::Wk, Weighting::Wd, Weighting::We] {
        for f in [0.3, 1.0, 4.0, 8.0, 40.0] {
            let s = jounce::nalgebra::Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
            let mut h = jounce::nalgebra::Complex::new(1.0, 0.0);
            for sec in w.sections() {
                // C (sI - A)^-1 B + D of the realisation
                let (a, b, c, d) = sec.state_space();
                let det = (s - a[0][0]) * (s - a[1][1]) - a[0][1] * a[1][0];
                let inv = [
                    [(s - a[1][1]) / det, a[0][1] / det],
                    [a[1][0] / det, (s - a[0][0]) / det],
                ];
                let x = [
                    inv[0][0] * b[0] + inv[0][1] * b[1],
                    inv[1][0] * b[0] + inv[1][1] * b[1],
                ];
                h *= x[0] * c[0] + x[1] * c[1] + d;
            }
            let want = w.transfer(s);
            assert!((h - want).norm() < 1e-12 * want.norm(), "{w:?} {f} Hz");
        }
    }
}

#[test]
fn iso8608_roads_have_the_class_variance() {
    // Class values of ISO 8608 (geometric means, 1e-6 m^3): A 16 .. H 262144, ratio 4.
    let want = [
        16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0,
    ];
    for (k, name) in ["A", "B", "C", "D", "E", "F", "G", "H"].iter().enumerate() {
        let c = Iso8608Class::from_name(name).unwrap();
        assert!((c.gd_n0() / 1e-6 - want[k]).abs() < 1e-9 * want[k]);
    }
    let c = Iso8608Class::C;
    let (n_min, n_max) = (0.01, 10.0);
    let count = 20_000;
    let road = HarmonicProfile::iso8608(c, n_min, n_max, count, 7).unwrap();
    // The realisation's variance, sum Gd(n_i) dn with one n_i drawn uniformly in each band,
    // against the integral of Gd: its mean, with the draws' standard deviation from Gd's own
    // moments over each band [a, b]: E Gd = g n0^2 (1/a - 1/b) / dn and
    // E Gd^2 = g^2 n0^4 (1/a^3 - 1/b^3) / (3 dn).
    let analytic = c.band_variance(n_min, n_max);
    let dn = (n_max - n_min) / count as f64;
    let (g, n0) = (c.gd_n0(), 0.1);
    let sd = (0..count)
        .map(|i| {
            let (a, b) = (n_min + i as f64 * dn, n_min + (i + 1) as f64 * dn);
            let m1 = g * n0 * n0 * (1.0 / a - 1.0 / b) / dn;
            let m2 = g * g * n0.powi(4) * (a.powi(-3) - b.powi(-3)) / (3.0 * dn);
            (m2 - m1 * m1).max(0.0) * dn * dn
        })
        .sum::<f64>()
        .sqrt();
    let dev = (road.variance() - analytic).abs();
    assert!(
        dev < 4.0 * sd && sd < 3e-3 * analytic,
        "variance {} vs {analytic}: {} standard deviations of {sd:e}",
        road.variance(),
        dev / sd
    );
    // A sampled record of 2 km (a coarser band, sampled well above its Nyquist rate): its
    // mean square is the variance within the statistical error of a finite record (the
    // lowest harmonics have only ~20 periods in 2 km).
    let coarse = HarmonicProfile::iso8608(c, 0.01, 1.0, 2000, 7).unwrap();
    let dx = 0.2;
    let m = (2000.0 / dx) as usize;
    let ms: f64 = (0..m)
        .map(|i| coarse.height(i as f64 * dx).powi(2))
        .sum::<f64>()
        / m as f64;
    let v = coarse.variance();
    assert!((ms / v - 1.0).abs() < 0.3, "mean square {ms} vs {v}");
    // Same seed, same road; another seed, another road.
    let again = HarmonicProfile::iso8608(c, n_min, n_max, 20_000, 7).unwrap();
    assert_eq!(road, again);
    let other = HarmonicProfile::iso8608(c, n_min, n_max, 20_000, 8).unwrap();
    assert_ne!(road.phase, other.phase);
    // Bad input is an error, not a panic.
    assert!(HarmonicProfile::iso8608(c, 0.0, 1.0, 10, 1).is_err());
    assert!(HarmonicProfile::iso8608(c, 1.0, 0.5, 10, 1).is_err());
    assert!(HarmonicProfile::iso8608(c, 0.1, 1.0, 0, 1).is_err());
    assert!(Iso8608Class::from_name("Z").is_err());
}

/// The rotational ride metrics of a linear half car (the preset's dampers made linear, 1500
/// and 1300 N s/m) on a harmonic road, in steady state: the We-weighted pitch acceleration
/// and the vibration total value against the car's frequency response written out here
/// (`(K + i w C - w^2 M) Q = F` of the four degrees of freedom, from the preset's numbers),
/// weighted by the weightings' magnitudes: `rms = |W(f)| w^2 |Q| / sqrt 2`, `vtv =
/// sqrt(a_wz^2 + (0.40 a_wpitch)^2)`. Exact and RK45.
#[test]
fn rotational_metrics_of_a_linear_half_car_match_its_frequency_response() {
    use jounce::analysis::ride::{RideOptions, ride};
    use jounce::integrators::Method;
    use jounce::model::vehicle::{ElementKind, HarmonicRoad, Vehicle, presets};
    use jounce::nalgebra::{Complex, Matrix4, Vector4};
    let mut spec = presets::preset("half-car").unwrap();
    for (e, c) in spec
        .elements
        .iter_mut()
        .filter(|e| e.kind == ElementKind::Damper)
        .zip([1500.0, 1300.0])
    {
        (e.slopes, e.breakpoints, e.damping) = (None, None, Some(c));
    }
    let (amplitude, freq_hz) = (0.01, 1.7);
    let car = Vehicle::<8>::system(&spec, HarmonicRoad { amplitude, freq_hz }).unwrap();
    // by hand: q = (z, theta, z_front_wheel, z_rear_wheel); a = 1.3, b = 1.5 m, V = 20 m/s
    let (a, b, tau) = (1.3, 1.5, 2.8 / 20.0);
    let m = Matrix4::from_diagonal(&Vector4::new(690.0, 1222.0, 40.0, 45.0));
    let front = Vector4::new(1.0, a, -1.0, 0.0);
    let rear = Vector4::new(1.0, -b, 0.0, -1.0);
    let (tf, tr) = (
        Vector4::new(0.0, 0.0, 1.0, 0.0),
        Vector4::new(0.0, 0.0, 0.0, 1.0),
    );
    let k = front * front.transpose() * 28e3
        + rear * rear.transpose() * 24e3
        + (tf * tf.transpose() + tr * tr.transpose()) * 200e3;
    let c = front * front.transpose() * 1500.0 + rear * rear.transpose() * 1300.0;
    let w = 2.0 * std::f64::consts::PI * freq_hz;
    let i = Complex::new(0.0, 1.0);
    // road A sin(w t) = Re(-i A e^{iwt}); the rear track tau later
    let rf = -i * amplitude;
    let rr = rf * (-i * w * tau).exp();
    let f = Vector4::new(
        Complex::new(0.0, 0.0),
        Complex::new(0.0, 0.0),
        rf * 200e3,
        rr * 200e3,
    );
    let dyn_m = k.map(|v| Complex::new(v, 0.0)) + c.map(|v| i * w * v)
        - m.map(|v| Complex::new(w * w * v, 0.0));
    let q = dyn_m.lu().solve(&f).unwrap();
    let acc = |j: usize| w * w * q[j].norm();
    let heave = Weighting::Wk.magnitude(freq_hz) * acc(0) / 2f64.sqrt();
    let pitch = Weighting::We.magnitude(freq_hz) * acc(1) / 2f64.sqrt();
    let vtv = (heave * heave + (0.40 * pitch).powi(2)).sqrt();
    let periods = 17.0;
    let settle = 20.0;
    let t_end = settle + periods / freq_hz;
    for method in [
        Method::Exact,
        Method::Rk45 {
            rtol: 1e-10,
            atol: 1e-12,
        },
    ] {
        let opts = RideOptions {
            settle,
            rotational: true,
            method,
            ..RideOptions::default()
        };
        let report = ride::<8, 16>(&car, t_end, &opts, None).unwrap();
        let mut worst: f64 = 0.0;
        let get = |name: &str| {
            (report.metrics.iter())
                .find(|x| x.name == name)
                .unwrap_or_else(|| panic!("no metric {name}"))
                .value
        };
        for (name, want) in [
            ("body.acc.wk.rms", heave),
            ("body.pitch.acc.we.rms", pitch),
            ("body.vtv", vtv),
        ] {
            let got = get(name);
            worst = worst.max((got - want).abs() / want);
            assert!(
                (got - want).abs() < 1e-6 * want,
                "{}: {name} {got} vs the frequency response's {want}",
                method.name()
            );
        }
        assert!(
            report.metrics.iter().all(|x| !x.name.contains("roll")),
            "a half car has no roll"
        );
        println!(
            "{}: pitch We r.m.s. {pitch:.6e} rad/s^2, vtv {vtv:.6e} m/s^2, within {worst:.1e} of the frequency response",
            method.name()
        );
    }
}
