//! The rotational vibration of a ride: the pitch and roll acceleration of the weighted
//! point's body through ISO 2631-1's rotational weighting `We`, each from a run of its own
//! (the weighting appended to the car's state as for the vertical one), and the vibration
//! total value that combines them with the vertical weighted acceleration by the standard's
//! axis multiplying factors.

use super::observer::Accum;
use super::*;

/// ISO 2631-1:1997 8.2.2.2 (comfort, seat surface): the multiplying factor of the weighted
/// pitch acceleration (rotation about the lateral axis, `r_y`) in the vibration total value
/// \[m/rad\].
pub const PITCH_FACTOR: f64 = 0.40;

/// ISO 2631-1:1997 8.2.2.2 (comfort, seat surface): the multiplying factor of the weighted
/// roll acceleration (rotation about the fore-and-aft axis, `r_x`) \[m/rad\].
pub const ROLL_FACTOR: f64 = 0.63;

/// Collects the weighted output of one rotational run on the grid, after the settling time.
pub(super) struct RotationObserver<'a, 'b, const N: usize, const M: usize> {
    w: &'b Weighted<'a, Declared<Vehicle<N>, N>, N, M>,
    dt: f64,
    next_k: u64,
    settle: f64,
    acc: Accum,
}

impl<'a, 'b, const N: usize, const M: usize> RotationObserver<'a, 'b, N, M> {
    pub(super) fn new(
        w: &'b Weighted<'a, Declared<Vehicle<N>, N>, N, M>,
        opts: &RideOptions,
    ) -> Self {
        RotationObserver {
            w,
            dt: opts.dt,
            next_k: 0,
            settle: opts.settle,
            acc: Accum::default(),
        }
    }

    /// The weighted r.m.s. and the VDV.
    pub(super) fn finish(&self) -> (f64, f64) {
        (
            self.acc.rms(self.dt),
            self.acc.integrals(self.dt).1.max(0.0).powf(0.25),
        )
    }
}

impl<const N: usize, const M: usize> Observer<VehicleMode, M> for RotationObserver<'_, '_, N, M> {
    fn sample(&mut self, t: f64, x: &State<M>, _mode: VehicleMode) -> Result<()> {
        // grid rows only, as the main run takes them
        if t < self.next_k as f64 * self.dt - 1e-9 * self.dt {
            return Ok(());
        }
        self.next_k += 1;
        if t >= self.settle - 1e-9 * self.dt {
            self.acc.push(self.w.weighted(x));
        }
        Ok(())
    }
}

/// The body whose rotation the point `point` feels: the point's own, or for a seat (a body of
/// its own, heave only) the body it stands on.
fn rotating_body<const N: usize>(v: &Vehicle<N>, point: &str) -> String {
    let body = point.split('.').next().unwrap_or(point);
    let spec = v.spec();
    match (spec.elements.iter()).find(|e| e.kind == ElementKind::Seat && e.name == body) {
        Some(seat) => {
            let under = seat.bottom.as_deref().unwrap_or(body);
            under.split('.').next().unwrap_or(under).to_string()
        }
        None => body.to_string(),
    }
}

/// The rotational metrics of a ride weighted at `point` whose vertical weighted r.m.s. is
/// `vertical`: per rotation of the point's body (pitch, roll) the `We`-weighted r.m.s. and
/// VDV from `run` (a run weighting that degree of freedom's acceleration), and the vibration
/// total value. A body without rotations gives the vertical value alone.
pub(super) fn metrics<const N: usize>(
    v: &Vehicle<N>,
    point: &str,
    vertical: f64,
    mut run: impl FnMut(State<N>) -> Result<(f64, f64)>,
) -> Result<Vec<Metric>> {
    let body = rotating_body(v, point);
    let n = N / 2;
    let mut out = Vec::new();
    let mut total = vertical * vertical;
    for (axis, factor, what) in [
        ("pitch", PITCH_FACTOR, "pitch (about the lateral axis)"),
        ("roll", ROLL_FACTOR, "roll (about the fore-and-aft axis)"),
    ] {
        let name = format!("{body}.{axis}");
        let Some(i) = v.dof_names().iter().position(|d| *d == name) else {
            continue;
        };
        let mut row = State::<N>::zeros();
        row[n + i] = 1.0;
        let (rms, vdv) = run(row)?;
        total += (factor * rms).powi(2);
        out.push(Metric {
            name: format!("{name}.acc.we.rms"),
            value: rms,
            unit: "rad/s^2",
            description: format!(
                "r.m.s. We-weighted angular acceleration of the body's {what} (ISO 2631-1)"
            ),
        });
        out.push(Metric {
            name: format!("{name}.acc.we.vdv"),
            value: vdv,
            unit: "rad/s^1.75",
            description: format!(
                "vibration dose value of the We-weighted angular acceleration of the body's {what}"
            ),
        });
    }
    out.push(Metric {
        name: format!("{point}.vtv"),
        value: total.sqrt(),
        unit: "m/s^2",
        description: format!(
            "vibration total value at the point (ISO 2631-1 eq. 10, comfort, seat surface): the vertical Wk r.m.s. with factor 1 and the We r.m.s. of the body's pitch and roll with {PITCH_FACTOR} and {ROLL_FACTOR} m/rad; the fore-and-aft, lateral and yaw axes are not modelled"
        ),
    });
    Ok(out)
}
