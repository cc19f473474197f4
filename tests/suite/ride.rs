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

#[test]
fn state_space_sections_realise_the_transfer_function() {
    for w in [Weighting::Wk, Weighting::Wd] {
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
