//! Frequency responses of a vehicle's linear systems to the road: in one regime (a mode of
//! the piecewise-linear model), or with every multi-slope damper replaced by its equivalent
//! linear damping at a stroke amplitude (the paper's Eq. 13 generalised), and the response
//! PSD on an ISO 8608 road.
//!
//! The road is `z(t) = Re(Z e^{i w t})`; a response `y = Re(Y e^{i w t})` has the frequency
//! response `H = Y / Z`. Either one track is driven (the others flat) or the road is one
//! profile met by every track at its delay behind the frontmost, `(x_front - x) / speed`, as
//! a ride drives it (a track's harmonic `phase` does not enter). An output is any linear
//! function of the state and the road: a state, a degree of freedom's acceleration, a body
//! point's displacement, velocity or acceleration, an element's travel or force (its dynamic
//! part: the static load has no frequency response).

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, clip};
use crate::model::declared::Declared;
use crate::model::vehicle::{ElementKind, Vehicle, VehicleMode};
use crate::model::{PiecewiseLinear, State};
use crate::numeric::Complex64;

/// Which road input a frequency response is to.
#[derive(Debug, Clone, PartialEq)]
pub enum RoadInput {
    /// The height under one track (by index); the other tracks flat.
    Track(usize),
    /// One profile under every track, each meeting it this many seconds after the frontmost
    /// (one delay per track).
    Delayed(Vec<f64>),
}

impl RoadInput {
    /// The multiplier of track `t`'s height at angular frequency `w`.
    fn weight(&self, t: usize, w: f64) -> Complex64 {
        match self {
            RoadInput::Track(k) => Complex64::new(f64::from(u8::from(*k == t)), 0.0),
            RoadInput::Delayed(d) => Complex64::from_polar(1.0, -w * d[t]),
        }
    }
}

/// An output of a frequency response: `y = row . x + sum (dz z + dzd dz/dt)` over the
/// tracks, differentiated once more in time when `rate` is set.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearOutput {
    /// Its name (`body.z`, `body.pitch.acc`, `front_damper.travel`, `tyre.force`).
    pub name: String,
    /// Its unit (`m`, `m/s^2`, `rad`, `N`).
    pub unit: String,
    /// Coefficients over the state.
    pub row: Vec<f64>,
    /// Road terms: `(track, dz, dzd)`.
    pub road: Vec<(usize, f64, f64)>,
    /// Whether the output is the time derivative of the form above.
    pub rate: bool,
}

/// The output `name` of `car` in `mode`: a state (`body.z`, `body.vz`), `<dof>.acc` (a
/// degree of freedom's acceleration), `<point>.z`, `<point>.vz` or `<point>.acc` for a body
/// point `<body>` or `<body>.<point>` (vertical), or `<element>.travel` / `<element>.force`
/// (extension from static \[m\], force positive in tension \[N\]). Errors name the option
/// `outputs` and list what exists.
pub fn linear_output<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    mode: VehicleMode,
    name: &str,
) -> Result<LinearOutput> {
    let v = car.description();
    let n = N / 2;
    let out = |unit: &str, row: Vec<f64>, road: Vec<(usize, f64, f64)>, rate: bool| LinearOutput {
        name: name.to_string(),
        unit: unit.to_string(),
        row,
        road,
        rate,
    };
    let unit_of = |k: usize| v.state_units()[k].to_string();
    if let Some(k) = v.state_index(name) {
        let mut row = vec![0.0; N];
        row[k] = 1.0;
        return Ok(out(&unit_of(k), row, Vec::new(), false));
    }
    if let Some((head, what)) = name.rsplit_once('.') {
        if let Some(e) = v.element_names().iter().position(|x| *x == head) {
            let f = v.element_form(e, mode);
            let mut row = vec![0.0; N];
            match what {
                "travel" => {
                    row[..n].copy_from_slice(&f.j);
                    let road = f.road.iter().map(|&(t, s)| (t, s, 0.0)).collect();
                    return Ok(out("m", row, road, false));
                }
                "force" if v.element_kind(e) == ElementKind::Friction => {
                    return Err(Error::InvalidOption {
                        name: "outputs",
                        value: clip(name),
                        why: "a friction element's force has no frequency response (while it sticks it is the force that holds it, while it slides a constant); ask for its travel",
                    });
                }
                "force" if v.sticking(mode).contains(&e) => {
                    return Err(Error::InvalidOption {
                        name: "outputs",
                        value: clip(name),
                        why: "in this regime the element holds its point still, and its force is the one that holds it, not a law of its travel; ask for another regime or its travel",
                    });
                }
                "force" => {
                    for i in 0..n {
                        row[i] = f.stiffness * f.j[i];
                        row[n + i] = f.damping * f.j[i];
                    }
                    let road = f
                        .road
                        .iter()
                        .map(|&(t, s)| (t, f.stiffness * s, f.damping * s))
                        .collect();
                    return Ok(out("N", row, road, false));
                }
                _ => {}
            }
        }
        if what == "acc"
            && let Some(i) = v.dof_names().iter().position(|d| d == head)
        {
            let mut row = vec![0.0; N];
            row[n + i] = 1.0;
            return Ok(out(&format!("{}/s^2", unit_of(i)), row, Vec::new(), true));
        }
        if matches!(what, "z" | "vz" | "acc")
            && let Ok(j) = v.point(head)
        {
            let mut row = vec![0.0; N];
            let (at, unit, rate) = match what {
                "z" => (0, "m", false),
                "vz" => (n, "m/s", false),
                _ => (n, "m/s^2", true),
            };
            row[at..at + n].copy_from_slice(&j);
            return Ok(out(unit, row, Vec::new(), rate));
        }
    }
    let mut known: Vec<String> = v.state_names().to_vec();
    known.extend(v.dof_names().iter().map(|d| format!("{d}.acc")));
    for e in v.element_names() {
        known.push(format!("{e}.travel"));
        known.push(format!("{e}.force"));
    }
    Err(Error::InvalidOption {
        name: "outputs",
        value: format!(
            "{} (this model's outputs: {}; and `<body>.<point>.z|vz|acc`)",
            clip(name),
            known.join(", ")
        ),
        why: "no such output",
    })
}

/// One output's response at one frequency: its complex amplitude and the size of what it was
/// computed from, so that a response that is rounding (the roll of a symmetric car under an
/// in-phase road) is told from a small one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// The complex amplitude, in the output's unit per metre of road.
    pub value: Complex64,
    /// The size of the terms summed into it: `sum_j |row_j| max_j |x_j|` over the state's
    /// response `x`, plus each road term's magnitude (times `w` for a rate). Rounding leaves
    /// `value` at a few `1e-16` of it, whatever the true response.
    pub scale: f64,
}

impl Response {
    /// Whether the phase means anything: the magnitude exceeds
    /// [`PHASE_FLOOR`](super::PHASE_FLOOR) of [`scale`](Self::scale)
    /// ([`super::phase_resolved`]).
    pub fn phase_resolved(&self) -> bool {
        super::phase_resolved(self.value.norm(), self.scale)
    }
}

/// The frequency response of every output in `outputs` of `car` in `mode` to `input`, per
/// frequency in `freqs` \[Hz\] (`result[k][i]`: output `i` at `freqs[k]`, in the output's
/// unit per metre of road). Refused where `i w I - A` is singular (a rigid-body mode at
/// `f = 0`).
pub fn frequency_response<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    mode: VehicleMode,
    input: &RoadInput,
    outputs: &[LinearOutput],
    freqs: &[f64],
) -> Result<Vec<Vec<Response>>> {
    let v = car.description();
    let tracks = v.spec().tracks.len();
    match input {
        RoadInput::Track(k) if *k >= tracks => {
            return Err(Error::InvalidOption {
                name: "track",
                value: format!("{k}"),
                why: "no such track",
            });
        }
        RoadInput::Delayed(d) if d.len() != tracks => {
            return Err(Error::InvalidOption {
                name: "track",
                value: format!("{} delays", d.len()),
                why: "give one delay per track",
            });
        }
        _ => {}
    }
    if let Some(&f) = freqs.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
        return Err(Error::InvalidOption {
            name: "f_min/f_max",
            value: format!("{f}"),
            why: "every frequency must be finite and >= 0 [Hz]",
        });
    }
    let a = car.matrix(mode);
    let columns: Vec<(State<N>, State<N>)> = (0..tracks).map(|t| v.road_input(mode, t)).collect();
    freqs
        .iter()
        .map(|&f| {
            let w = 2.0 * std::f64::consts::PI * f;
            let iw = Complex64::new(0.0, w);
            let m = DMatrix::<Complex64>::from_fn(N, N, |i, j| {
                let aij = Complex64::new(-a[(i, j)], 0.0);
                if i == j { iw + aij } else { aij }
            });
            let u: Vec<Complex64> = (0..tracks).map(|t| input.weight(t, w)).collect();
            let b = DVector::<Complex64>::from_fn(N, |i, _| {
                (0..tracks)
                    .map(|t| u[t] * (Complex64::new(columns[t].0[i], 0.0) + iw * columns[t].1[i]))
                    .sum()
            });
            let x = m.lu().solve(&b).ok_or_else(|| Error::InvalidOption {
                name: "f_min",
                value: format!("{f}"),
                why: "i w I - A is singular at this frequency (a rigid-body mode at 0 Hz): start above 0",
            })?;
            let largest = x.iter().fold(0.0f64, |m, xi| m.max(xi.norm()));
            Ok(outputs
                .iter()
                .map(|o| {
                    let mut y: Complex64 = o.row.iter().zip(x.iter()).map(|(r, xi)| xi * *r).sum();
                    let mut scale = o.row.iter().map(|r| r.abs()).sum::<f64>() * largest;
                    for &(t, dz, dzd) in &o.road {
                        let term = u[t] * (Complex64::new(dz, 0.0) + iw * dzd);
                        y += term;
                        scale += term.norm();
                    }
                    if o.rate {
                        Response {
                            value: y * iw,
                            scale: scale * w,
                        }
                    } else {
                        Response { value: y, scale }
                    }
                })
                .collect())
        })
        .collect()
}

/// The frequency response of `car`'s linear system in `mode` to the road height under
/// `track`: per frequency \[Hz\], the complex amplitude of every state (per metre of road),
/// `(i w I - A)^-1 (b_z + i w b_zd)`. Refused for a singular `i w I - A` (a rigid-body mode
/// at `f = 0`).
pub fn road_frf<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    mode: VehicleMode,
    track: usize,
    freqs: &[f64],
) -> Result<Vec<nalgebra::SVector<Complex64, N>>> {
    let v = car.description();
    if track >= v.spec().tracks.len() {
        return Err(Error::InvalidOption {
            name: "track",
            value: format!("{track}"),
            why: "no such track",
        });
    }
    let a = car.matrix(mode).map(|x| Complex64::new(x, 0.0));
    let (bz, bzd) = v.road_input(mode, track);
    freqs
        .iter()
        .map(|&f| {
            let w = 2.0 * std::f64::consts::PI * f;
            let iw = Complex64::new(0.0, w);
            let m = DMatrix::<Complex64>::from_fn(N, N, |i, j| {
                if i == j { iw - a[(i, j)] } else { -a[(i, j)] }
            });
            let b =
                DVector::<Complex64>::from_fn(N, |i, _| Complex64::new(bz[i], 0.0) + iw * bzd[i]);
            m.lu()
                .solve(&b)
                .map(|x| nalgebra::SVector::<Complex64, N>::from_fn(|i, _| x[i]))
                .ok_or_else(|| Error::InvalidOption {
                    name: "freq_hz",
                    value: format!("{f}"),
                    why: "i w I - A is singular at this frequency (a rigid-body mode)",
                })
        })
        .collect()
}

/// The damping \[N s/m\] of the linear damper that dissipates the same energy per cycle as a
/// piecewise-linear damper under a harmonic stroke `v = V sin(w t)`: Eq. (13) of the paper
/// generalised to any number of slopes. `slopes` are `c_0 .. c_{n-1}` and `breakpoints`
/// `v_1 < .. < v_{n-1}` \[m/s\] as in a model file (the force continuous, `F(0) = 0`), and
/// `amplitude` is `V` \[m/s\]. In closed form:
/// `c_eq = (2 / (pi V^2)) integral_{-V}^{V} F(u) u / sqrt(V^2 - u^2) du`, piece by piece. For
/// two slopes meeting at 0 it is `(c_0 + c_1) / 2`.
pub fn equivalent_damping(slopes: &[f64], breakpoints: &[f64], amplitude: f64) -> Result<f64> {
    let bad = |name: &'static str, value: f64, why: &'static str| Error::InvalidParameter {
        name,
        value,
        why,
    };
    if slopes.is_empty() || breakpoints.len() + 1 != slopes.len() {
        return Err(bad(
            "breakpoints",
            breakpoints.len() as f64,
            "a damper with n slopes has n - 1 breakpoints",
        ));
    }
    if let Some(&c) = slopes.iter().find(|c| !c.is_finite()) {
        return Err(bad("slopes", c, "every slope must be finite"));
    }
    if breakpoints.iter().any(|b| !b.is_finite()) || breakpoints.windows(2).any(|w| w[1] <= w[0]) {
        return Err(bad(
            "breakpoints",
            f64::NAN,
            "breakpoints must be finite and strictly increasing",
        ));
    }
    if !(amplitude.is_finite() && amplitude > 0.0) {
        return Err(bad(
            "amplitude",
            amplitude,
            "the velocity amplitude must be finite and > 0 [m/s]",
        ));
    }
    // Offsets f_r of F = c_r v + f_r, continuous, zero at v = 0.
    let n = slopes.len();
    let r0 = breakpoints.iter().filter(|&&b| b <= 0.0).count();
    let mut f = vec![0.0; n];
    for r in r0..n - 1 {
        f[r + 1] = f[r] + (slopes[r] - slopes[r + 1]) * breakpoints[r];
    }
    for r in (1..=r0).rev() {
        f[r - 1] = f[r] + (slopes[r] - slopes[r - 1]) * breakpoints[r - 1];
    }
    let v = amplitude;
    let root = |u: f64| (v * v - u * u).max(0.0).sqrt();
    // Antiderivatives of u^2 / sqrt(V^2 - u^2) and u / sqrt(V^2 - u^2).
    let i2 = |u: f64| 0.5 * v * v * (u / v).clamp(-1.0, 1.0).asin() - 0.5 * u * root(u);
    let i1 = |u: f64| -root(u);
    let mut total = 0.0;
    for r in 0..n {
        let lo = if r == 0 {
            -v
        } else {
            breakpoints[r - 1].clamp(-v, v)
        };
        let hi = if r == n - 1 {
            v
        } else {
            breakpoints[r].clamp(-v, v)
        };
        if hi > lo {
            total += slopes[r] * (i2(hi) - i2(lo)) + f[r] * (i1(hi) - i1(lo));
        }
    }
    Ok(2.0 * total / (std::f64::consts::PI * v * v))
}

/// An ISO 8608 road class driven at a speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoRoad {
    /// The class.
    pub class: crate::model::iso8608::Iso8608Class,
    /// The speed \[m/s\].
    pub speed: f64,
}

/// The one-sided PSD of a linear output of `car` in `mode` driven through track `track` by an
/// ISO 8608 road of `road.class` at `road.speed`: `|H(f)|^2 Gd(f / v) / v` per frequency \[Hz\], where
/// `H` is the response of `row . x` (over the state) per metre of road height (see
/// [`road_frf`]); for an acceleration give the rates' row and multiply by `(2 pi f)^2`
/// (`acceleration = true` does that). Units: the output's squared per Hz.
pub fn road_response_psd<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    mode: VehicleMode,
    track: usize,
    row: &State<N>,
    acceleration: bool,
    road: IsoRoad,
    freqs: &[f64],
) -> Result<Vec<f64>> {
    let IsoRoad { class, speed } = road;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::InvalidParameter {
            name: "speed",
            value: speed,
            why: "must be finite and > 0 [m/s]",
        });
    }
    if let Some(&f) = freqs.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(Error::InvalidParameter {
            name: "freqs",
            value: f,
            why: "every frequency must be finite and > 0 [Hz]",
        });
    }
    let h = road_frf(car, mode, track, freqs)?;
    Ok(freqs
        .iter()
        .zip(&h)
        .map(|(&f, x)| {
            let mut y: Complex64 = (0..N).map(|i| x[i] * row[i]).sum();
            if acceleration {
                // d/dt of a velocity phasor: times i w
                y *= Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
            }
            y.norm_sqr() * class.gd(f / speed) / speed
        })
        .collect())
}

#[cfg(test)]
mod linearisation_tests {
    use super::*;

    /// Two slopes meeting at 0 give Eq. (13); three slopes with offset breakpoints against a
    /// direct midpoint quadrature of the energy per cycle in the phase angle.
    #[test]
    fn equivalent_damping_is_eq13_and_the_energy_balance() {
        let c = equivalent_damping(&[515.0, 2750.0], &[0.0], 0.3).unwrap();
        assert!((c - 0.5 * (515.0 + 2750.0)).abs() < 1e-12 * c);
        let (slopes, bps) = ([800.0, 1500.0, 3000.0, 1200.0], [-0.2, 0.05, 0.4]);
        for v in [0.03, 0.1, 0.3, 1.0, 5.0] {
            let c = equivalent_damping(&slopes, &bps, v).unwrap();
            // F(u) = integral_0^u c(v) dv, regime by regime (independent of the offsets above)
            let force = |u: f64| -> f64 {
                let (a, b, sign) = if u >= 0.0 {
                    (0.0, u, 1.0)
                } else {
                    (u, 0.0, -1.0)
                };
                let mut edges = vec![f64::NEG_INFINITY];
                edges.extend(bps);
                edges.push(f64::INFINITY);
                let mut f = 0.0;
                for r in 0..slopes.len() {
                    let lo = edges[r].max(a);
                    let hi = edges[r + 1].min(b);
                    if hi > lo {
                        f += slopes[r] * (hi - lo);
                    }
                }
                sign * f
            };
            let m = 200_000;
            let mut e = 0.0;
            for k in 0..m {
                let th = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / m as f64;
                let u = v * th.sin();
                e += force(u) * u;
            }
            e *= 2.0 * std::f64::consts::PI / m as f64;
            let want = e / (std::f64::consts::PI * v * v);
            assert!((c - want).abs() < 1e-5 * want, "V = {v}: {c} vs {want}");
        }
        assert!(equivalent_damping(&[1.0, 2.0], &[], 1.0).is_err());
        assert!(equivalent_damping(&[1.0], &[], 0.0).is_err());
    }
}
