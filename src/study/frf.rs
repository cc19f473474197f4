//! Frequency responses to the road (`jounce frf`, `jounce.frf`): checked options, the run,
//! and the table both front ends write.
//!
//! The response is that of one linear system: the regime the vehicle is in at rest
//! (`nominal`), the regime at rest with named elements changed (`NAME=REGIME,...`), or every
//! multi-slope damper replaced, frequency by frequency, by the linear damping that
//! dissipates as much energy per cycle at the stroke it then makes under a road of the given
//! amplitude (`equivalent`: the paper's Eq. 13 generalised, solved as a fixed point; stops
//! and tyres keep their regimes at rest). With an ISO 8608 road and a speed the response PSD
//! `|H|^2 Gd(f / v) / v` and its r.m.s. over the band are added.

use nalgebra::Complex;

use super::{ModelSource, check, check_freq};
use crate::analysis::frf::{
    LinearOutput, Response, RoadInput, equivalent_damping, frequency_response, linear_output,
};
use crate::analysis::modes::{Regimes, given_regimes};
use crate::error::clip;
use crate::model::Declared;
use crate::model::iso8608::Iso8608Class;
use crate::model::vehicle::{
    ElementKind, HarmonicRoad, OnVehicle, Vehicle, VehicleMode, VehicleSpec, with_vehicle,
};
use crate::{Error, Result};

/// Most frequencies of one response.
pub const MAX_FRF_POINTS: usize = 100_000;
/// Most outputs of one response.
pub const MAX_FRF_OUTPUTS: usize = 256;
/// Most values (points times outputs) of one response: its table stays within some tens of
/// MB.
pub const MAX_FRF_VALUES: usize = 1_000_000;
/// Most fixed-point iterations of the equivalent damping at one frequency.
const MAX_EQUIVALENT_ITERATIONS: usize = 500;

/// The options of a frequency response.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct FrfRequest {
    /// Output names (see [`linear_output`]).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "NAME[,NAME...]",
            value_delimiter = ',',
            required = true,
            help = "Outputs, comma-separated: a state (body.z, body.vz), a degree of freedom's acceleration (body.z.acc, body.pitch.acc), a body point's vertical z, vz or acc (body.front.acc), an element's travel or force (front_damper.travel, front_tyre.force)"
        )
    )]
    pub outputs: Vec<String>,
    /// Drive only this track (by name); `None`: the road under every track at its delay.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "NAME",
            help = "Drive the road under this track only (the others flat); by default the road runs under every track at its delay behind the front one"
        )
    )]
    pub track: Option<String>,
    /// Lowest frequency \[Hz\] (> 0).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "HZ",
            allow_hyphen_values = true,
            help = "Lowest frequency [Hz] (> 0)"
        )
    )]
    pub f_min: f64,
    /// Highest frequency \[Hz\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "HZ",
            allow_hyphen_values = true,
            help = "Highest frequency [Hz]"
        )
    )]
    pub f_max: f64,
    /// Number of frequencies, both ends included.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "N",
            default_value_t = 200,
            help = "Number of frequencies, both ends included (logarithmically spaced)"
        )
    )]
    pub points: usize,
    /// Linearly spaced frequencies instead of logarithmically.
    #[cfg_attr(
        feature = "cli",
        arg(long, help = "Space the frequencies linearly instead")
    )]
    pub linear: bool,
    /// `nominal`, `equivalent` or `NAME=REGIME[,NAME=REGIME...]`.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "WHICH",
            default_value = "nominal",
            help = "The linear system: nominal (the regime at rest), equivalent (every multi-slope damper at its equivalent linear damping for the stroke under --amplitude, frequency by frequency), or ELEMENT=REGIME[,ELEMENT=REGIME...] (the regime at rest with these elements changed)"
        )
    )]
    pub regime: String,
    /// Road amplitude \[m\] of `equivalent`.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "M",
            allow_hyphen_values = true,
            help = "Road amplitude [m] of --regime equivalent"
        )
    )]
    pub amplitude: Option<f64>,
    /// Speed \[m/s\]: the delays between tracks and the ISO road's temporal PSD (default the
    /// model's).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "M/S",
            allow_hyphen_values = true,
            help = "Forward speed [m/s] (replaces the model's): the delays between tracks and the ISO road's spectrum in time"
        )
    )]
    pub speed: Option<f64>,
    /// `iso8608:CLASS`: add the response PSD on this road.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "ROAD",
            help = "Add the response PSD on this road: iso8608:CLASS (A..H), with its r.m.s. over the band in rms.csv"
        )
    )]
    pub road: Option<String>,
}

/// A frequency response.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfReport {
    /// The model's name.
    pub model: String,
    /// The frequencies \[Hz\].
    pub freqs: Vec<f64>,
    /// The outputs (names, units).
    pub outputs: Vec<LinearOutput>,
    /// `response[k][i]`: output `i` at `freqs[k]` per metre of road.
    pub response: Vec<Vec<Complex<f64>>>,
    /// `phase_resolved[k][i]`: whether that response's phase means anything
    /// ([`Response::phase_resolved`]); frf.csv leaves the others' phases NaN.
    pub phase_resolved: Vec<Vec<bool>>,
    /// The linear system: the regimes' label, or `equivalent at A m`.
    pub regime: String,
    /// What drives it (`the road under every track at 20 m/s`, `track front`).
    pub input: String,
    /// `equivalent`: per multi-slope damper its name and equivalent damping at every
    /// frequency \[N s/m\].
    pub equivalent: Vec<(String, Vec<f64>)>,
    /// With a road: the response PSD per frequency and output (unit^2/Hz) ...
    pub psd: Option<Vec<Vec<f64>>>,
    /// ... and each output's r.m.s. over the band (trapezoidal rule over `freqs`).
    pub rms: Option<Vec<f64>>,
    /// The road class and speed of the PSD.
    pub road: Option<(Iso8608Class, f64)>,
}

impl FrfReport {
    /// The column names of `frf.csv`: `f_hz`, then `<output>.mag` and `<output>.phase_deg`
    /// per output, then `<output>.psd` per output (with a road), then `<damper>.c_eq`
    /// (`equivalent`).
    pub fn columns(&self) -> Vec<String> {
        let mut c = vec!["f_hz".to_string()];
        for o in &self.outputs {
            c.push(format!("{}.mag", o.name));
            c.push(format!("{}.phase_deg", o.name));
        }
        if self.psd.is_some() {
            c.extend(self.outputs.iter().map(|o| format!("{}.psd", o.name)));
        }
        c.extend(self.equivalent.iter().map(|(n, _)| format!("{n}.c_eq")));
        c
    }

    /// Units and meanings of [`columns`](Self::columns), in order.
    pub fn column_docs(&self) -> Vec<(String, String)> {
        let mut d = vec![("Hz".to_string(), "frequency".to_string())];
        for o in &self.outputs {
            d.push((
                per_metre(&o.unit),
                format!(
                    "magnitude of the response of `{}` per metre of road height",
                    o.name
                ),
            ));
            d.push((
                "deg".into(),
                format!(
                    "phase of `{}` relative to the road height, in (-180, 180]; NaN where the response is rounding (its magnitude at most {:e} of the terms it sums)",
                    o.name,
                    crate::analysis::PHASE_FLOOR
                ),
            ));
        }
        if self.psd.is_some() {
            for o in &self.outputs {
                let squared = if o.unit.contains('/') {
                    format!("({})^2/Hz", o.unit)
                } else {
                    format!("{}^2/Hz", o.unit)
                };
                d.push((
                    squared,
                    format!("one-sided PSD of `{}` on the ISO 8608 road", o.name),
                ));
            }
        }
        for (n, _) in &self.equivalent {
            d.push((
                "N s/m".into(),
                format!("equivalent linear damping of `{n}` at this frequency"),
            ));
        }
        d
    }

    /// The rows of `frf.csv`, in [`columns`](Self::columns)' order.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        (0..self.freqs.len())
            .map(|k| {
                let mut r = vec![self.freqs[k]];
                for (h, &resolved) in self.response[k].iter().zip(&self.phase_resolved[k]) {
                    r.push(h.norm());
                    r.push(if resolved { phase_deg(*h) } else { f64::NAN });
                }
                if let Some(p) = &self.psd {
                    r.extend_from_slice(&p[k]);
                }
                r.extend(self.equivalent.iter().map(|(_, c)| c[k]));
                r
            })
            .collect()
    }
}

/// The unit of a response per metre of road: `m/m`, `(m/s^2)/m`.
pub fn per_metre(unit: &str) -> String {
    if unit.contains('/') {
        format!("({unit})/m")
    } else {
        format!("{unit}/m")
    }
}

/// The phase of `h` in degrees, in (-180, 180].
fn phase_deg(h: Complex<f64>) -> f64 {
    let p = h.arg().to_degrees();
    if p <= -180.0 { p + 360.0 } else { p }
}

/// `n` frequencies from `lo` to `hi`, both included, log- or linearly spaced.
pub fn frf_grid(lo: f64, hi: f64, n: usize, linear: bool) -> Result<Vec<f64>> {
    check_freq("f_min", lo)?;
    check_freq("f_max", hi)?;
    if hi <= lo {
        return Err(Error::InvalidOption {
            name: "f_max",
            value: format!("{hi}"),
            why: "must be greater than {f_min}",
        });
    }
    if !(2..=MAX_FRF_POINTS).contains(&n) {
        return Err(Error::InvalidOption {
            name: "points",
            value: format!("{n}"),
            why: "a frequency response needs at least 2 points and at most 100000",
        });
    }
    Ok((0..n)
        .map(|i| {
            let s = i as f64 / (n - 1) as f64;
            if i == 0 {
                lo
            } else if i == n - 1 {
                hi
            } else if linear {
                lo + (hi - lo) * s
            } else {
                lo * (hi / lo).powf(s)
            }
        })
        .collect())
}

/// The frequency response `r` asks for on `model`.
pub fn frf(model: &ModelSource, r: &FrfRequest) -> Result<FrfReport> {
    let freqs = frf_grid(r.f_min, r.f_max, r.points, r.linear)?;
    if r.outputs.is_empty() || r.outputs.len() > MAX_FRF_OUTPUTS {
        return Err(Error::InvalidOption {
            name: "outputs",
            value: format!("{} names", r.outputs.len()),
            why: "name between 1 and 256 outputs",
        });
    }
    if r.outputs.len() * freqs.len() > MAX_FRF_VALUES {
        return Err(Error::InvalidOption {
            name: "points",
            value: format!("{} points x {} outputs", freqs.len(), r.outputs.len()),
            why: "a frequency response holds at most 1e6 values (points times outputs): ask for fewer points or outputs",
        });
    }
    let spec = &model.spec;
    let placeholder = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    with_vehicle(spec, placeholder, Frf { model, r, freqs })
}

/// [`frf_of`] on a vehicle.
struct Frf<'a> {
    model: &'a ModelSource,
    r: &'a FrfRequest,
    freqs: Vec<f64>,
}

impl OnVehicle for Frf<'_> {
    type Output = FrfReport;
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> Result<FrfReport> {
        frf_of::<N>(self.model, &car, self.r, self.freqs)
    }
}

fn frf_of<const N: usize>(
    model: &ModelSource,
    car: &Declared<Vehicle<N>, N>,
    r: &FrfRequest,
    freqs: Vec<f64>,
) -> Result<FrfReport> {
    let spec = &model.spec;
    let v = car.description();
    let speed = match r.speed {
        Some(s) => Some(check(
            "speed",
            s,
            0.0,
            false,
            1e4,
            "must be finite, > 0 and at most 1e4 m/s",
        )?),
        None => spec.speed,
    };
    let (input, input_text) = road_input(spec, r.track.as_deref(), speed)?;
    let road = iso_road(r.road.as_deref(), speed)?;
    let regime = r.regime.trim();
    let (response, label, equivalent, outputs) = if regime == "equivalent" {
        let a = r.amplitude.ok_or(Error::InvalidOption {
            name: "amplitude",
            value: "(none)".into(),
            why: "the equivalent damping depends on the stroke: give the road amplitude {amplitude} [m]",
        })?;
        let a = check(
            "amplitude",
            a,
            0.0,
            false,
            super::MAX_AMPLITUDE,
            "must be finite, > 0 and at most 1e6 m",
        )?;
        let (resp, eq, outputs) = equivalent_response::<N>(spec, &r.outputs, &input, &freqs, a)?;
        (
            resp,
            format!("equivalent linear dampers at a road amplitude of {a} m"),
            eq,
            outputs,
        )
    } else {
        if r.amplitude.is_some() {
            return Err(Error::InvalidOption {
                name: "amplitude",
                value: format!("{}", r.amplitude.unwrap_or_default()),
                why: "a linear system's response does not depend on the amplitude: it applies with {regime} equivalent only",
            });
        }
        let mode = linear_mode(v, regime)?;
        let outputs = r
            .outputs
            .iter()
            .map(|o| linear_output(car, mode, o.trim()))
            .collect::<Result<Vec<_>>>()?;
        let resp = frequency_response(car, mode, &input, &outputs, &freqs)?;
        (resp, v.mode_label(mode), Vec::new(), outputs)
    };
    let phase_resolved = response
        .iter()
        .map(|r| r.iter().map(Response::phase_resolved).collect())
        .collect();
    let response: Vec<Vec<Complex<f64>>> = response
        .iter()
        .map(|r| r.iter().map(|h| h.value).collect())
        .collect();
    let (psd, rms) = match road {
        None => (None, None),
        Some((class, s)) => {
            let (psd, rms) = response_psd(&freqs, &response, class, s);
            (Some(psd), Some(rms))
        }
    };
    Ok(FrfReport {
        model: spec.name.clone(),
        freqs,
        outputs,
        response,
        phase_resolved,
        regime: label,
        input: input_text,
        equivalent,
        psd,
        rms,
        road,
    })
}

/// What drives the response: the road under one named track, or under every track at its
/// delay behind the front one (which needs the speed when the tracks lie at different x);
/// with its description.
fn road_input(
    spec: &VehicleSpec,
    track: Option<&str>,
    speed: Option<f64>,
) -> Result<(RoadInput, String)> {
    Ok(match track {
        Some(name) => {
            let Some(k) = spec.tracks.iter().position(|t| t.name == name) else {
                let names: Vec<&str> = spec.tracks.iter().map(|t| t.name.as_str()).collect();
                return Err(Error::InvalidOption {
                    name: "track",
                    value: format!("{} (this model's tracks: {})", clip(name), names.join(", ")),
                    why: "no such track",
                });
            };
            (
                RoadInput::Track(k),
                format!("the road under track `{name}` alone"),
            )
        }
        None => {
            let front = spec
                .tracks
                .iter()
                .map(|t| t.x)
                .fold(f64::NEG_INFINITY, f64::max);
            if spec.tracks.iter().all(|t| t.x == front) {
                (
                    RoadInput::Delayed(vec![0.0; spec.tracks.len()]),
                    "the road under every track".to_string(),
                )
            } else {
                let Some(s) = speed else {
                    return Err(Error::InvalidOption {
                        name: "speed",
                        value: "(none)".into(),
                        why: "the tracks lie at different x, so the road reaches them at delays that need a speed: give {speed}, or {track} to drive one track",
                    });
                };
                (
                    RoadInput::Delayed(spec.tracks.iter().map(|t| (front - t.x) / s).collect()),
                    format!("the road under every track at {s} m/s"),
                )
            }
        }
    })
}

/// The ISO 8608 road of a response PSD (`iso8608:CLASS`) and the speed it is met at.
fn iso_road(road: Option<&str>, speed: Option<f64>) -> Result<Option<(Iso8608Class, f64)>> {
    Ok(match road {
        None => None,
        Some(text) => {
            let class = text
                .strip_prefix("iso8608:")
                .ok_or_else(|| Error::InvalidOption {
                    name: "road",
                    value: clip(text),
                    why: "a frequency response's road is iso8608:CLASS (A..H)",
                })
                .and_then(Iso8608Class::from_name)?;
            let Some(s) = speed else {
                return Err(Error::InvalidOption {
                    name: "speed",
                    value: "(none)".into(),
                    why: "an ISO 8608 road's PSD in time needs the speed: give {speed}",
                });
            };
            Some((class, s))
        }
    })
}

/// The mode of a linear system named `regime`: `nominal` (the regime at rest) or
/// `ELEMENT=REGIME,...` (the regime at rest with these elements changed).
fn linear_mode<const N: usize>(v: &Vehicle<N>, regime: &str) -> Result<VehicleMode> {
    Ok(match regime {
        "nominal" => {
            let mode = v.mode_at_rest();
            if let Some(&e) = v.sticking(mode).iter().find(|&&e| {
                matches!(
                    v.element_kind(e),
                    ElementKind::Skyhook | ElementKind::Groundhook
                )
            }) {
                let name = v.element_names()[e];
                return Err(Error::InvalidOption {
                    name: "regime",
                    value: format!("nominal (`{}` holds its point at rest)", clip(name)),
                    why: "an on-off skyhook or groundhook at rest holds its hook point still, so the regime at rest is no linear car's; give the damper's regime (ELEMENT=on++ or ELEMENT=off++, say), or use `steady` and `ride` for the switching car",
                });
            }
            mode
        }
        text => match Regimes::parse(text)? {
            Regimes::Given(list) => {
                let regimes = given_regimes(v, &list)?;
                v.mode_of(&regimes).ok_or(Error::InvalidOption {
                    name: "regime",
                    value: clip(text),
                    why: "no such combination of regimes",
                })?
            }
            _ => {
                return Err(Error::InvalidOption {
                    name: "regime",
                    value: clip(text),
                    why: "expected nominal, equivalent or ELEMENT=REGIME[,ELEMENT=REGIME...]",
                });
            }
        },
    })
}

/// The response PSD of every output, `|H|^2 Gd(f / s) / s`, on the ISO road `class` met at
/// `s` m/s, and its r.m.s. over the band (trapezoidal).
fn response_psd(
    freqs: &[f64],
    response: &[Vec<Complex<f64>>],
    class: Iso8608Class,
    s: f64,
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let psd: Vec<Vec<f64>> = freqs
        .iter()
        .zip(response)
        .map(|(&f, hs)| {
            hs.iter()
                .map(|h| h.norm_sqr() * class.gd(f / s) / s)
                .collect()
        })
        .collect();
    let rms = (0..response.first().map_or(0, Vec::len))
        .map(|i| {
            let mut var = 0.0;
            for k in 1..freqs.len() {
                var += 0.5 * (psd[k][i] + psd[k - 1][i]) * (freqs[k] - freqs[k - 1]);
            }
            var.sqrt()
        })
        .collect();
    (psd, rms)
}

/// The multi-slope dampers of `spec` (slopes and breakpoints given, or a table of points):
/// index, slopes, breakpoints. A friction element is refused: it has no equivalent linear
/// damping here (at rest it sticks, and a response of the car held stuck would be silently
/// wrong for any stroke).
fn multi_slope_dampers(spec: &VehicleSpec) -> Result<Vec<MultiSlope>> {
    if let Some(e) = spec
        .elements
        .iter()
        .find(|e| e.kind == ElementKind::Friction)
    {
        return Err(Error::InvalidOption {
            name: "regime",
            value: format!("equivalent (friction `{}`)", clip(&e.name)),
            why: "a friction element has no equivalent linear damping here; `steady` and `ride` give the car's response with its sticking",
        });
    }
    if let Some(e) = (spec.elements.iter())
        .find(|e| matches!(e.kind, ElementKind::Skyhook | ElementKind::Groundhook))
    {
        return Err(Error::InvalidOption {
            name: "regime",
            value: format!("equivalent ({} `{}`)", e.kind.name(), clip(&e.name)),
            why: "an on-off damper has no equivalent linear damping here (at rest it would stay held or off); `steady` and `ride` give the switching car's response, `--regime ELEMENT=on++` the damper fixed on",
        });
    }
    let mut out = Vec::new();
    for (i, e) in spec.elements.iter().enumerate() {
        if let Some((s, b)) = crate::model::vehicle::damper_slopes(e, i)?
            && s.len() > 1
        {
            out.push((i, s, b));
        }
    }
    Ok(out)
}

type Responses = (
    Vec<Vec<Response>>,
    Vec<(String, Vec<f64>)>,
    Vec<LinearOutput>,
);

/// The response with every multi-slope damper at its equivalent damping, frequency by
/// frequency: `c = c_eq(V)` with `V` the damper's stroke-rate amplitude under a road of
/// amplitude `a` when it has damping `c` (a fixed point, iterated from the stroke of a
/// fixed body).
fn equivalent_response<const N: usize>(
    spec: &VehicleSpec,
    names: &[String],
    input: &RoadInput,
    freqs: &[f64],
    a: f64,
) -> Result<Responses> {
    let dampers = multi_slope_dampers(spec)?;
    let mut response = Vec::with_capacity(freqs.len());
    let mut eq: Vec<(String, Vec<f64>)> = dampers
        .iter()
        .map(|(i, _, _)| {
            (
                spec.elements[*i].name.clone(),
                Vec::with_capacity(freqs.len()),
            )
        })
        .collect();
    let mut outputs = Vec::new();
    for &f in freqs {
        let c = settle_equivalent::<N>(spec, &dampers, input, f, a)?;
        let car = with_dampings::<N>(spec, &dampers, &c)?;
        let mode = car.description().mode_at_rest();
        outputs = names
            .iter()
            .map(|o| linear_output(&car, mode, o.trim()))
            .collect::<Result<Vec<_>>>()?;
        response.push(frequency_response(&car, mode, input, &outputs, &[f])?.remove(0));
        for (slot, ci) in eq.iter_mut().zip(&c) {
            slot.1.push(*ci);
        }
    }
    Ok((response, eq, outputs))
}

/// A multi-slope damper: its element index, slopes and breakpoints.
type MultiSlope = (usize, Vec<f64>, Vec<f64>);

/// The car of `spec` with each of the `dampers` linear at the damping `c` (in order).
fn with_dampings<const N: usize>(
    spec: &VehicleSpec,
    dampers: &[MultiSlope],
    c: &[f64],
) -> Result<crate::model::declared::Declared<Vehicle<N>, N>> {
    let mut s = spec.clone();
    for ((i, _, _), &ci) in dampers.iter().zip(c) {
        let e = &mut s.elements[*i];
        e.slopes = None;
        e.breakpoints = None;
        e.table = None;
        e.damping = Some(ci);
    }
    let placeholder = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    Vehicle::<N>::system(&s, placeholder)
}

/// The equivalent dampings of the `dampers` at `f` Hz under a road of amplitude `a`: the
/// fixed point of c -> c_eq(stroke-rate amplitude at c), to 1e-13 relative, within
/// [`MAX_EQUIVALENT_ITERATIONS`].
fn settle_equivalent<const N: usize>(
    spec: &VehicleSpec,
    dampers: &[MultiSlope],
    input: &RoadInput,
    f: f64,
    a: f64,
) -> Result<Vec<f64>> {
    let w = 2.0 * std::f64::consts::PI * f;
    let mut c: Vec<f64> = dampers
        .iter()
        .map(|(_, s, b)| equivalent_damping(s, b, w * a))
        .collect::<Result<_>>()?;
    let mut done = dampers.is_empty();
    for it in 0..MAX_EQUIVALENT_ITERATIONS {
        if done {
            break;
        }
        let car = with_dampings::<N>(spec, dampers, &c)?;
        let mode = car.description().mode_at_rest();
        let travel: Vec<LinearOutput> = dampers
            .iter()
            .map(|(i, _, _)| {
                linear_output(&car, mode, &format!("{}.travel", spec.elements[*i].name))
            })
            .collect::<Result<_>>()?;
        let h = frequency_response(&car, mode, input, &travel, &[f])?;
        let next: Vec<f64> = dampers
            .iter()
            .zip(&h[0])
            .map(|((_, s, b), hd)| {
                equivalent_damping(s, b, (w * a * hd.value.norm()).max(f64::MIN_POSITIVE))
            })
            .collect::<Result<_>>()?;
        let change = c
            .iter()
            .zip(&next)
            .map(|(x, y)| (x - y).abs() / y.abs().max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        // Plain iteration first; averaged steps after a while damp an oscillating one.
        let relax = if it < 50 { 1.0 } else { 0.5 };
        for (x, y) in c.iter_mut().zip(&next) {
            *x += relax * (y - *x);
        }
        done = change <= 1e-13;
    }
    if !done {
        return Err(Error::AtPoint {
            point: format!("f_hz = {f}"),
            source: Box::new(Error::InvalidOption {
                name: "regime",
                value: "equivalent".into(),
                why: "the equivalent damping did not settle within 500 iterations",
            }),
        });
    }
    Ok(c)
}
