//! A vehicle over a road at a speed: the road named as the command line names it
//! (`iso8608:C`, `bump:0.05:0.5`, `profile:FILE`, ...), checked options, and the run.

use std::path::Path;

use crate::analysis::ride::HistorySink;
use crate::analysis::ride::{MAX_RIDE_SAMPLES, RideOptions, RideReport, ride, ride_history_names};
use crate::error::clip;
use crate::integrators::Method;
use crate::model::Declared;
use crate::model::iso8608::{HarmonicProfile, Iso8608Class};
use crate::model::profile::{MAX_KNOTS, Profile};
use crate::model::vehicle::{OnVehicle, Road, Surface, Vehicle, VehicleSpec, with_vehicle};
use crate::{Error, Result};

use super::{ModelSource, check};

/// Longest CSV profile read \[bytes\].
pub const MAX_PROFILE_BYTES: u64 = 64 << 20;

/// What a ride is asked for (the `jounce ride` flags).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct RideRequest {
    /// The road: `iso8608:CLASS`, `bump:HEIGHT:LENGTH[:AT]`, `pothole:DEPTH:LENGTH[:AT]`,
    /// `ramp:HEIGHT:LENGTH[:AT]`, `step:HEIGHT[:AT]` (metres; `AT` where the shape starts,
    /// default 5 m) or `profile:FILE` (a CSV of distance_m,height_m).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "ROAD",
            help = "The road: iso8608:CLASS (A..H, a random road of that class), bump:HEIGHT:LENGTH[:AT], pothole:DEPTH:LENGTH[:AT], ramp:HEIGHT:LENGTH[:AT], step:HEIGHT[:AT] (metres; AT is where the shape starts, default 5 m), or profile:FILE (a CSV of distance_m,height_m)"
        )
    )]
    pub road: String,
    /// Forward speed \[m/s\].
    #[cfg_attr(feature = "cli", arg(skip))]
    pub speed: f64,
    /// Road length driven \[m\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "M",
            help = "Road length driven [m] (the run lasts length / speed)"
        )
    )]
    pub length: f64,
    /// Seed of the random road.
    #[cfg_attr(feature = "cli", arg(skip = 1u64))]
    pub seed: u64,
    /// A second seed for tracks whose name contains `right`.
    #[cfg_attr(feature = "cli", arg(skip))]
    pub right_seed: Option<u64>,
    /// Sample spacing of the random road's profile \[m\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            default_value_t = 0.05,
            value_name = "M",
            help = "Sample spacing of the random road's profile [m]"
        )
    )]
    pub dx: f64,
    /// Natural cubic spline (else straight lines) between samples of sampled profiles.
    #[cfg_attr(
        feature = "cli",
        arg(
            long = "interp",
            value_name = "INTERP",
            action = clap::ArgAction::Set,
            value_parser = interp_parser(),
            default_value = "linear",
            help = "Interpolation of sampled profiles (iso8608, profile:FILE)"
        )
    )]
    pub cubic: bool,
    /// Lowest spatial frequency of the random road \[cycles/m\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            default_value_t = 0.011,
            value_name = "N",
            help = "Spatial band of the random road [cycles/m]: lowest, highest (ISO 8608's 0.011 to 2.83 by default)"
        )
    )]
    pub n_min: f64,
    /// Highest spatial frequency of the random road \[cycles/m\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            default_value_t = 2.83,
            value_name = "N",
            help = "Highest spatial frequency of the random road [cycles/m]"
        )
    )]
    pub n_max: f64,
    /// Harmonics the random road is built from.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            default_value_t = 1000,
            value_name = "N",
            help = "Harmonics the random road is built from (then sampled every --dx)"
        )
    )]
    pub harmonics: usize,
    /// Body point whose vertical acceleration is weighted (default: the heaviest body).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "POINT",
            help = "Body point whose vertical acceleration is weighted (`body` or `body.point`; default the heaviest body, the sprung mass)"
        )
    )]
    pub point: Option<String>,
    /// Output grid spacing \[s\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            default_value_t = 1e-3,
            value_name = "S",
            help = "Output grid spacing [s] (metrics, spectra, time histories)"
        )
    )]
    pub dt: f64,
    /// The integrator.
    #[cfg_attr(feature = "cli", arg(skip))]
    pub method: Method,
    /// Seconds at the start left out of every metric (`None`: [`default_settle`]), counted
    /// from the start of the road proper (after any lead-in).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "S",
            help = "Seconds at the start left out of every metric and spectrum (the history keeps them); default: 0 for a bump, pothole, ramp or step, and for iso8608 and profile roads the first second (at most a tenth of the run), counted from the start of the road proper"
        )
    )]
    pub settle: Option<f64>,
    /// How the ride starts: 0 (the default) at rest on the road as it is at the start (every
    /// track at its wheelbase delay); `L` > 0 at rest on level ground, with a lead-in of `L`
    /// metres that eases the road in from height and slope 0 (see
    /// [`Profile::after_lead_in`]) before the road proper begins \[m\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            default_value_t = 0.0,
            allow_hyphen_values = true,
            value_name = "M",
            help = "How the ride starts. 0 (default): at rest on the road as it is at the start (each track at its wheelbase delay). M > 0: at rest on level ground, then M metres of lead-in that ease the road in from height and slope 0 (a cubic) before the road proper; the history includes the lead-in, and every metric starts where the road proper does"
        )
    )]
    pub lead_in: f64,
    /// Also weight the pitch and roll of the weighted point's body with ISO 2631-1's `We` and
    /// report the vibration total value (one more run per rotation).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            help = "Also weight the pitch and roll of the weighted point's body with ISO 2631-1's rotational weighting We and report the vibration total value <point>.vtv (vertical Wk, pitch x 0.40 m/rad, roll x 0.63 m/rad); one more run per rotation"
        )
    )]
    pub rotational: bool,
    /// Most integrator steps of each run (`None`: 50,000 per simulated second, at least
    /// 1,000,000; [`default_max_steps`](crate::analysis::ride::default_max_steps)).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "N",
            help = "Most integrator steps of each run; default 50,000 per simulated second, at least 1,000,000 (RK45 at rtol 1e-10 takes about 4,500 per second over an ISO road at 20 m/s). A run that needs more stops with an error"
        )
    )]
    pub max_steps: Option<usize>,
}

/// `--interp linear|cubic` as [`RideRequest::cubic`].
#[cfg(feature = "cli")]
fn interp_parser() -> impl clap::builder::TypedValueParser<Value = bool> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new([
        PossibleValue::new("linear").help("Straight lines between samples"),
        PossibleValue::new("cubic").help("Natural cubic spline"),
    ])
    .map(|s| s == "cubic")
}

/// The settling time of a ride when none is asked for \[s\]: none for a shape met from a
/// level road (bump, pothole, ramp, step: the car rests until it arrives), and for a random or
/// measured road the first second (at most a tenth of the run), in which the start at rest
/// on the road, moving under a still car, gives way to the road's own response.
pub fn default_settle(road: &str, t_end: f64) -> f64 {
    if road.starts_with("iso8608:") || road.starts_with("profile:") {
        (0.1 * t_end).min(1.0)
    } else {
        0.0
    }
}

impl Default for RideRequest {
    fn default() -> Self {
        RideRequest {
            road: String::new(),
            speed: 0.0,
            length: 0.0,
            seed: 1,
            right_seed: None,
            dx: 0.05,
            cubic: false,
            n_min: 0.011,
            n_max: 2.83,
            harmonics: 1000,
            point: None,
            dt: 1e-3,
            method: Method::Exact,
            settle: None,
            lead_in: 0.0,
            rotational: false,
            max_steps: None,
        }
    }
}

/// A checked ride, ready to run.
#[derive(Debug, Clone)]
pub struct RideSetup {
    /// The vehicle, at the requested speed.
    pub spec: VehicleSpec,
    /// Its road.
    pub road: Road,
    /// Metric options (point, grid, Welch segment).
    pub opts: RideOptions,
    /// Duration \[s\]: (lead-in + length) / speed.
    pub t_end: f64,
    /// When the road proper starts \[s\]: 0 without a lead-in, else the time the front track
    /// needs to reach it (the lead-in and the wheelbase behind it, at the speed); every metric
    /// starts here (plus the settling time), the history from 0.
    pub road_start: f64,
}

fn num(field: &'static str, s: &str) -> Result<f64> {
    s.parse::<f64>().map_err(|_| Error::InvalidOption {
        name: field,
        value: clip(s),
        why: "expected a number",
    })
}

/// The surface named by `r.road` (and `seed` for an ISO road).
pub fn surface(r: &RideRequest, seed: u64) -> Result<Surface> {
    let bad = |why: &'static str| road_error(r, why);
    let (kind, rest) = r.road.split_once(':').ok_or_else(|| {
        bad("expected iso8608:CLASS, bump:H:L[:AT], pothole:D:L[:AT], ramp:H:L[:AT], step:H[:AT] or profile:FILE")
    })?;
    let (p, start) = match kind {
        "iso8608" => (iso_road(r, rest, seed)?, None),
        "bump" | "pothole" | "ramp" | "step" => {
            let (p, at) = shape_road(r, kind, rest)?;
            (p, Some(at))
        }
        "profile" => {
            let p = file_road(r, rest)?;
            let start = p.knots().first().copied();
            (p, start)
        }
        _ => {
            return Err(bad(
                "unknown road kind (iso8608, bump, pothole, ramp, step, profile)",
            ));
        }
    };
    if let Some(start) = start
        && start >= r.length
    {
        return Err(Error::InvalidOption {
            name: "road",
            value: clip(&format!("{}: starts at {start} m", r.road)),
            why: "the road's shape starts at or beyond the end of the ride ({length}): it is never met",
        });
    }
    Ok(Surface::Profile(p))
}

/// An error about the `road` the request names.
fn road_error(r: &RideRequest, why: &'static str) -> Error {
    Error::InvalidOption {
        name: "road",
        value: clip(&r.road),
        why,
    }
}

/// `iso8608:CLASS`: a random road of the class (`rest`) from `seed`, sampled over the ride.
fn iso_road(r: &RideRequest, rest: &str, seed: u64) -> Result<Profile> {
    let class = Iso8608Class::from_name(rest)
        .map_err(|_| road_error(r, "the ISO 8608 class is one of A..H"))?;
    let h = HarmonicProfile::iso8608(class, r.n_min, r.n_max, r.harmonics, seed)?;
    // Its checks name the library's parameters; said here as the flags.
    h.sampled(r.length, r.dx, r.cubic).map_err(|e| match e {
        Error::InvalidParameter { name, value, why } => Error::InvalidOption {
            name: if name == "dx" { "dx" } else { "length" },
            value: format!("{value}"),
            why,
        },
        other => other,
    })
}

/// A shape of the `kind` bump, pothole, ramp or step with its fields `rest` (heights and
/// lengths in metres, then an optional start, 5 m by default), and where it starts.
fn shape_road(r: &RideRequest, kind: &str, rest: &str) -> Result<(Profile, f64)> {
    let bad = |why: &'static str| road_error(r, why);
    let parts: Vec<&str> = rest.split(':').collect();
    let n = if kind == "step" { 1 } else { 2 };
    if parts.len() < n || parts.len() > n + 1 {
        return Err(bad(
            "wrong number of fields for this shape (heights and lengths in metres, then an optional start)",
        ));
    }
    let h = num("road", parts[0])?;
    let l = if n > 1 { num("road", parts[1])? } else { 1.0 };
    let at = parts
        .get(n)
        .map(|s| num("road", s))
        .transpose()?
        .unwrap_or(5.0);
    let p = match kind {
        "bump" => Profile::bump(at, l, h),
        "pothole" => Profile::pothole(at, l, h),
        "ramp" => Profile::ramp(at, l, h),
        _ => Profile::step(at, h),
    };
    // A shape's own checks name its fields as the library does (`length`, `x0`): said here
    // as fields of `road`, not to be confused with `length`.
    let p = p.map_err(|e| match e {
        Error::InvalidParameter { name, .. } => bad(match name {
            "x0" => "AT (where the shape starts) must be finite and within 1e9 m",
            "length" => "the shape's LENGTH must be finite, > 0 and at most 1e9 m",
            _ => "the shape's HEIGHT (DEPTH) must be finite and within 1000 m",
        }),
        other => other,
    })?;
    Ok((p, at))
}

/// `profile:FILE`: a measured road, which must reach the end of the ride.
fn file_road(r: &RideRequest, rest: &str) -> Result<Profile> {
    let p = read_profile(Path::new(rest), r.cubic)?;
    let end = p.knots().last().copied().unwrap_or(0.0);
    if end < r.length {
        return Err(Error::InvalidOption {
            name: "road",
            value: clip(&format!("{rest}: ends at {end} m")),
            why: "the profile ends before the ride does ({length}); beyond its last row the road would be held level: shorten {length} or give the whole road",
        });
    }
    Ok(p)
}

/// The factor to metres of a profile column named with its unit: `distance_m`, `height_mm`,
/// `x [m]`, `z (mm)`; `None` when the name carries no unit jounce knows.
fn profile_unit(name: &str) -> Option<f64> {
    let n = name.trim().to_ascii_lowercase();
    let unit = n
        .strip_suffix(']')
        .and_then(|r| r.rsplit_once('['))
        .or_else(|| n.strip_suffix(')').and_then(|r| r.rsplit_once('(')))
        .map(|(_, u)| u.trim())
        .or_else(|| n.rsplit_once('_').map(|(_, u)| u))?;
    match unit {
        "m" => Some(1.0),
        "mm" => Some(1e-3),
        _ => None,
    }
}

/// A measured profile: CSV with a header naming its columns with their unit (distance_m,
/// height_m; `_mm` for millimetres), then one row per point.
pub fn read_profile(path: &Path, cubic: bool) -> Result<Profile> {
    // A regular file of at most 64 MiB, read through a bound: never a device (/dev/zero
    // reads for ever) or a FIFO (opening one waits for a writer), nor a file that grows.
    let text =
        crate::files::read_text(path, MAX_PROFILE_BYTES).map_err(|e| Error::InvalidOption {
            name: "road",
            value: clip(&format!("{}: {e}", path.display())),
            why: "cannot read the profile file (a regular CSV file of at most 64 MiB)",
        })?;
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let at = |what: String| clip(&format!("{}: {what}", path.display()));
    let header = rd.headers().map_err(|e| Error::InvalidOption {
        name: "road",
        value: at(e.to_string()),
        why: "malformed CSV (expected a header, then distance_m,height_m per row)",
    })?;
    let mut scale = [1.0; 2];
    for (k, s) in scale.iter_mut().enumerate() {
        let name = header.get(k).unwrap_or("").trim();
        *s = profile_unit(name).ok_or_else(|| Error::InvalidOption {
            name: "road",
            value: at(format!("header `{}`", header.iter().collect::<Vec<_>>().join(","))),
            why: if name.parse::<f64>().is_ok() {
                "the first row holds numbers: a profile starts with a header naming its two columns with their unit (distance_m,height_m, or _mm)"
            } else {
                "each of the first two header names must end in its unit, _m or _mm (distance_m,height_mm; `x [m]` too)"
            },
        })?;
    }
    let (mut x, mut z) = (Vec::new(), Vec::new());
    for (i, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| Error::InvalidOption {
            name: "road",
            value: clip(&format!("{}: {e}", path.display())),
            why: "malformed CSV (expected a header, then distance_m,height_m per row)",
        })?;
        if x.len() >= MAX_KNOTS {
            return Err(Error::InvalidOption {
                name: "road",
                value: clip(&path.display().to_string()),
                why: "the profile has more than 1,000,000 rows",
            });
        }
        let field = |k: usize| -> Result<f64> {
            rec.get(k)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::InvalidOption {
                    name: "road",
                    value: clip(&format!("{}: row {}", path.display(), i + 2)),
                    why: "each row needs two finite numbers: distance_m, height_m",
                })
        };
        let xi = field(0)? * scale[0];
        if x.last().is_some_and(|&prev| xi <= prev) {
            return Err(Error::InvalidOption {
                name: "road",
                value: at(format!("row {}: distance {xi} m", i + 2)),
                why: "the profile's distances must increase strictly from row to row",
            });
        }
        x.push(xi);
        z.push(field(1)? * scale[1]);
    }
    let p = if cubic {
        Profile::cubic(&x, &z)
    } else {
        Profile::linear(&x, &z)
    };
    p.map_err(|_| Error::InvalidOption {
        name: "road",
        value: at(format!("{} rows", x.len())),
        why: if cubic {
            "a profile needs at least 2 rows (3 for {interp} cubic) and at most 1,000,000"
        } else {
            "a profile needs at least 2 rows and at most 1,000,000"
        },
    })
}

/// Check `r` and build the vehicle's road: everything but the run.
pub fn prepare(model: &ModelSource, r: &RideRequest) -> Result<RideSetup> {
    let (speed, length, lead_in) = check_numbers(r)?;
    let mut spec = model.spec.clone();
    spec.speed = Some(speed);
    // With a lead-in every track starts on level ground: the road proper starts where the
    // rearmost track stood at the start of a ride without one, `behind` metres back.
    let behind = {
        let xs = spec.tracks.iter().map(|t| t.x);
        xs.clone().fold(f64::NEG_INFINITY, f64::max) - xs.fold(f64::INFINITY, f64::min)
    };
    let behind = if behind.is_finite() { behind } else { 0.0 };
    let shift = if lead_in > 0.0 { lead_in + behind } else { 0.0 };
    if let Some(st) = r.settle
        && !(st.is_finite() && st >= 0.0 && st < length / speed)
    {
        return Err(Error::InvalidOption {
            name: "settle",
            value: clip(&format!("{st}")),
            why: "the settling time must be finite, >= 0 and shorter than the road's length / speed [s]",
        });
    }
    let road_start = shift / speed;
    let t_end = road_start + length / speed;
    if t_end / r.dt > MAX_RIDE_SAMPLES {
        return Err(Error::InvalidOption {
            name: "length",
            value: clip(&format!("{length}")),
            why: "length / speed / dt exceeds 1e7 grid rows; shorten the road or raise {dt}",
        });
    }
    let road = ride_road(r, &spec, lead_in, behind)?;
    let opts = RideOptions {
        point: r.point.clone(),
        dt: r.dt,
        segment: welch_segment(((t_end - road_start) / r.dt) as usize),
        method: r.method,
        settle: road_start
            + r.settle
                .unwrap_or_else(|| default_settle(&r.road, length / speed)),
        rotational: r.rotational,
        max_steps: r.max_steps,
        ..RideOptions::default()
    };
    Ok(RideSetup {
        spec,
        road,
        opts,
        t_end,
        road_start,
    })
}

/// The request's speed, length, step sizes and lead-in checked: (speed, length, lead-in).
fn check_numbers(r: &RideRequest) -> Result<(f64, f64, f64)> {
    let speed = check(
        "speed",
        r.speed,
        0.0,
        false,
        1e3,
        "must be finite, > 0 and at most 1000 m/s",
    )?;
    let length = check(
        "length",
        r.length,
        0.0,
        false,
        1e6,
        "must be finite, > 0 and at most 1e6 m",
    )?;
    check(
        "dx",
        r.dx,
        0.0,
        false,
        1e3,
        "must be finite, > 0 and at most 1000 m",
    )?;
    check(
        "dt",
        r.dt,
        1e-6,
        true,
        1.0,
        "must be finite and in [1e-6, 1] s",
    )?;
    let lead_in = check(
        "lead_in",
        r.lead_in,
        0.0,
        true,
        1e5,
        "must be finite, >= 0 and at most 1e5 m",
    )?;
    Ok((speed, length, lead_in))
}

/// The road of the ride: the requested surface after `lead_in` metres of level ground (the
/// rearmost track `behind` metres back), and the right-hand tracks' own random road when a
/// second seed is given.
fn ride_road(r: &RideRequest, spec: &VehicleSpec, lead_in: f64, behind: f64) -> Result<Road> {
    let lead = |s: Surface| -> Result<Surface> {
        match s {
            Surface::Profile(p) if lead_in > 0.0 => Ok(Surface::Profile(
                p.after_lead_in(-behind, lead_in)
                    .map_err(|e| Error::InvalidOption {
                        name: "lead_in",
                        value: clip(&format!("{lead_in}")),
                        why: match e {
                            Error::InvalidParameter { why, .. } => why,
                            _ => "the road cannot follow this lead-in",
                        },
                    })?
                    .0,
            )),
            s => Ok(s),
        }
    };
    let mut road = Road::surface(lead(surface(r, r.seed)?)?);
    if let Some(seed) = r.right_seed {
        if !r.road.starts_with("iso8608:") {
            return Err(Error::InvalidOption {
                name: "right_seed",
                value: seed.to_string(),
                why: "a second seed applies to a random road (iso8608:CLASS) only",
            });
        }
        if !spec.tracks.iter().any(|t| t.name.contains("right")) {
            return Err(Error::InvalidOption {
                name: "right_seed",
                value: seed.to_string(),
                why: "the model has no track whose name contains `right` (it would change nothing)",
            });
        }
        let right = lead(surface(r, seed)?)?;
        for t in spec.tracks.iter().filter(|t| t.name.contains("right")) {
            road = road.with_track(&t.name, right.clone());
        }
    }
    Ok(road)
}

/// The Welch segment of a record of `samples` samples: 8192 samples, fewer for short
/// records (at least 4 half-overlapping segments where the record allows, never under 64
/// samples).
fn welch_segment(samples: usize) -> usize {
    if samples >= 64 {
        let quarter = (samples * 2 / 5).max(64);
        (1usize << (usize::BITS - 1 - quarter.leading_zeros())).min(8192)
    } else {
        64
    }
}

impl RideSetup {
    /// Names and units of the columns `history` receives from [`RideSetup::run`]: time, the
    /// point's acceleration, its weighted acceleration, element forces, road heights. (They
    /// depend on the model alone: the car is assembled on level ground for them, so that a
    /// long road's tracks are converted to time once, by the run.)
    pub fn history_names(&self) -> Result<Vec<(String, &'static str)>> {
        struct Names<'a>(&'a RideOptions);
        impl OnVehicle for Names<'_> {
            type Output = Vec<(String, &'static str)>;
            fn run<const N: usize, const W: usize>(
                self,
                car: Declared<Vehicle<N>, N>,
            ) -> Result<Self::Output> {
                Ok(ride_history_names(&car, self.0))
            }
        }
        with_vehicle(&self.spec, Road::surface(Surface::Flat), Names(&self.opts))
    }

    /// Run the ride; `history`, when given, receives every grid row.
    pub fn run<'h>(&self, history: Option<&'h mut HistorySink<'h>>) -> Result<RideReport> {
        struct Ride<'a, 'h> {
            t_end: f64,
            opts: &'a RideOptions,
            history: Option<&'h mut HistorySink<'h>>,
        }
        impl OnVehicle for Ride<'_, '_> {
            type Output = RideReport;
            fn run<const N: usize, const W: usize>(
                self,
                car: Declared<Vehicle<N>, N>,
            ) -> Result<RideReport> {
                ride::<N, W>(&car, self.t_end, self.opts, self.history)
            }
        }
        let job = Ride {
            t_end: self.t_end,
            opts: &self.opts,
            history,
        };
        with_vehicle(&self.spec, self.road.clone(), job)
    }
}
