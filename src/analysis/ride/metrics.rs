//! The ride report's metrics from what the observer recorded: the point's accelerations
//! (unweighted and weighted r.m.s., VDV, peaks, crest factor), suspension travel, dynamic
//! tyre loads, the fractions of time on the stops and in the air, the road's r.m.s.

use super::observer::RideObserver;
use super::*;

/// The metrics of a ride of `v` (weighted at `point`) that ended at `t_final`.
pub(super) fn metrics<const N: usize, const M: usize>(
    v: &Vehicle<N>,
    obs: &RideObserver<'_, '_, '_, N, M>,
    point: &str,
    opts: &RideOptions,
    t_final: f64,
) -> Vec<Metric> {
    let dur = t_final - opts.settle;
    let mut metrics = acceleration_metrics(obs, point, opts, dur);
    let static_f = v.static_forces();
    for (e, name) in v.element_names().iter().enumerate() {
        metrics.extend(element_metrics(v, obs, e, name, static_f[e], opts.dt, dur));
    }
    for (t, track) in v.spec().tracks.iter().enumerate() {
        metrics.push(metric(
            &format!("road.{}.rms", track.name),
            obs.road[t].rms(opts.dt),
            "m",
            "r.m.s. road height under the track",
        ));
    }
    metrics
}

/// The duration and settling time, and the accelerations of the weighted `point`: r.m.s.
/// unweighted and weighted, VDV, peaks and crest factor.
fn acceleration_metrics<const N: usize, const M: usize>(
    obs: &RideObserver<'_, '_, '_, N, M>,
    point: &str,
    opts: &RideOptions,
    dur: f64,
) -> Vec<Metric> {
    let dt = opts.dt;
    let wk = opts.weighting.name();
    vec![
        metric(
            "duration",
            dur,
            "s",
            "time the metrics cover: the run after the settling time",
        ),
        metric(
            "settle",
            opts.settle,
            "s",
            "time at the start of the run (any lead-in included) left out of every metric and spectrum",
        ),
        metric(
            &format!("{point}.acc.rms"),
            obs.acc.rms(dt),
            "m/s^2",
            "r.m.s. vertical acceleration of the point, unweighted",
        ),
        metric(
            &format!("{point}.acc.{wk}.rms"),
            obs.accw.rms(dt),
            "m/s^2",
            "r.m.s. frequency-weighted vertical acceleration (ISO 2631-1)",
        ),
        metric(
            &format!("{point}.acc.{wk}.vdv"),
            obs.accw.integrals(dt).1.max(0.0).powf(0.25),
            "m/s^1.75",
            "vibration dose value of the weighted acceleration, (integral a_w^4 dt)^(1/4)",
        ),
        metric(
            &format!("{point}.acc.{wk}.peak"),
            obs.accw.cpeak,
            "m/s^2",
            "largest absolute weighted acceleration of the continuous solution (turning points located between the grid rows)",
        ),
        metric(
            &format!("{point}.acc.{wk}.peak_grid"),
            obs.accw.peak,
            "m/s^2",
            "largest absolute weighted acceleration on the output grid",
        ),
        metric(
            &format!("{point}.acc.{wk}.crest"),
            obs.accw.cpeak / obs.accw.rms(dt),
            "-",
            "crest factor: continuous peak over r.m.s. of the weighted acceleration",
        ),
    ]
}

/// The metrics of element `e` (`name`, static force `static_f`): a suspension spring's
/// travel, a stop's engaged fraction, a tyre's dynamic load and airborne fraction.
fn element_metrics<const N: usize, const M: usize>(
    v: &Vehicle<N>,
    obs: &RideObserver<'_, '_, '_, N, M>,
    e: usize,
    name: &str,
    static_f: f64,
    dt: f64,
    dur: f64,
) -> Vec<Metric> {
    let time = &obs.regime_time[e];
    let frac = |r: usize| time.get(r).copied().unwrap_or(0.0) / dur;
    let mut metrics = Vec::new();
    match v.element_kind(e) {
        ElementKind::Spring | ElementKind::Seat if v.between_bodies(e) => {
            metrics.push(metric(
                &format!("{name}.travel.rms"),
                obs.travel[e].rms(dt),
                "m",
                "r.m.s. suspension travel (deflection from static)",
            ));
            metrics.push(metric(
                &format!("{name}.travel.peak"),
                obs.travel[e].cpeak,
                "m",
                "largest absolute suspension travel of the continuous solution",
            ));
            metrics.push(metric(
                &format!("{name}.travel.peak_grid"),
                obs.travel[e].peak,
                "m",
                "largest absolute suspension travel on the output grid",
            ));
        }
        ElementKind::BumpStop | ElementKind::ReboundStop => {
            metrics.push(metric(
                &format!("{name}.engaged_fraction"),
                // every stage of a progressive stop
                time.iter().skip(1).sum::<f64>() / dur,
                "-",
                "fraction of the time the stop is engaged (from the events)",
            ));
        }
        ElementKind::Friction => {
            let stick = v.regime_names(e).iter().position(|r| r == "stick");
            metrics.push(metric(
                &format!("{name}.stick_fraction"),
                stick.map_or(0.0, frac),
                "-",
                "fraction of the time the friction element sticks (from the events)",
            ));
            metrics.push(metric(
                &format!("{name}.force.rms"),
                obs.load[e].rms(dt),
                "N",
                "r.m.s. friction force (the holding force while it sticks)",
            ));
        }
        ElementKind::Skyhook | ElementKind::Groundhook => {
            let names = v.regime_names(e);
            let share = |prefix: &str| {
                (names.iter().enumerate())
                    .filter(|(_, r)| r.starts_with(prefix))
                    .map(|(r, _)| frac(r))
                    .sum::<f64>()
            };
            metrics.push(metric(
                &format!("{name}.on_fraction"),
                share("on"),
                "-",
                "fraction of the time the damper is on, at c_on (from the events)",
            ));
            // (a sampled controller holds nothing)
            if names.iter().any(|r| r.starts_with("held")) {
                metrics.push(metric(
                    &format!("{name}.held_fraction"),
                    share("held"),
                    "-",
                    "fraction of the time the damper holds its hook point still (from the events)",
                ));
            }
            metrics.push(metric(
                &format!("{name}.force.rms"),
                obs.load[e].rms(dt),
                "N",
                "r.m.s. damper force (the holding force while it holds)",
            ));
        }
        ElementKind::Tyre => {
            let s = static_f.abs();
            let rms = obs.load[e].rms(dt);
            metrics.push(metric(
                &format!("{name}.dynamic_load.rms"),
                rms,
                "N",
                "r.m.s. dynamic tyre load (contact force minus static load)",
            ));
            // A tyre without static load (a model without gravity) has no ratio.
            if s > 0.0 {
                metrics.push(metric(
                    &format!("{name}.dynamic_load.ratio"),
                    rms / s,
                    "-",
                    "r.m.s. dynamic tyre load over the static load",
                ));
            }
            metrics.push(metric(
                &format!("{name}.dynamic_load.peak"),
                obs.load[e].cpeak,
                "N",
                "largest absolute dynamic tyre load of the continuous solution",
            ));
            metrics.push(metric(
                &format!("{name}.dynamic_load.peak_grid"),
                obs.load[e].peak,
                "N",
                "largest absolute dynamic tyre load on the output grid",
            ));
            if v.regime_names(e).len() > 1 {
                metrics.push(metric(
                    &format!("{name}.airborne_fraction"),
                    frac(1),
                    "-",
                    "fraction of the time the tyre is off the road (from the events)",
                ));
            }
        }
        _ => {}
    }
    metrics
}

fn metric(name: &str, value: f64, unit: &'static str, description: &str) -> Metric {
    Metric {
        name: name.into(),
        value,
        unit,
        description: description.into(),
    }
}
