//! Elements and their regimes: the affine force law of every regime of a spring, damper
//! (linear, with slopes and breakpoints, or a table of points), stop (linear or in stages),
//! tyre or anti-roll bar, the guards that change it, and the regime an element is in at a
//! deflection and rate.

use super::*;

/// The regime of element `e` at deflection `d` and extension rate `v` (a skyhook's or
/// groundhook's also at its hook point's velocity `p`).
pub(super) fn regime_at(e: &Element, d: f64, v: f64, p: f64) -> usize {
    match e.kind {
        ElementKind::Damper => e.breakpoints.iter().filter(|&&b| b <= v).count(),
        ElementKind::BumpStop => e.breakpoints.iter().filter(|&&s| d + s < 0.0).count(),
        ElementKind::ReboundStop => e.breakpoints.iter().filter(|&&s| d - s > 0.0).count(),
        ElementKind::Tyre => usize::from(e.breakpoints[0] - d < 0.0),
        ElementKind::Friction => match v.partial_cmp(&0.0) {
            Some(std::cmp::Ordering::Less) => SLIP_DOWN,
            Some(std::cmp::Ordering::Greater) => SLIP_UP,
            _ => STICK,
        },
        ElementKind::Skyhook | ElementKind::Groundhook if e.clock.is_some() => {
            // The controller's setting for the signs it is at, strictly: off where either is
            // zero (at rest). The signs a zero takes are the ones the rule maps to off, so
            // that a sample while it stays zero (the car at rest) keeps the damper off.
            let sky = e.kind == ElementKind::Skyhook;
            let on = if sky { p * v > 0.0 } else { p * v < 0.0 };
            let (mut pb, mut vb) = (p > 0.0, v > 0.0);
            if p == 0.0 {
                pb = vb != sky;
            } else if v == 0.0 {
                vb = pb != sky;
            }
            4 * usize::from(on) + 2 * usize::from(pb) + usize::from(vb)
        }
        ElementKind::Skyhook | ElementKind::Groundhook => {
            let up = usize::from(v > 0.0);
            match p.partial_cmp(&0.0) {
                Some(std::cmp::Ordering::Greater) => 2 + up,
                Some(std::cmp::Ordering::Less) => up,
                _ => HELD + up,
            }
        }
        _ => 0,
    }
}

pub(super) fn regime_of(e: &Element, mode: VehicleMode) -> usize {
    if e.laws.len() < 2 {
        0
    } else {
        (mode.0 / e.stride) as usize % e.laws.len()
    }
}

pub(super) fn check_name(field: &str, name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(bad(
            field.into(),
            format!(
                "`{}`: a name is 1 to 64 characters of letters, digits, `_` and `-`",
                crate::error::clip(name)
            ),
        ))
    }
}

/// An element's regimes as the assembly takes them.
pub(super) struct Regimes {
    /// The force law of every regime.
    pub laws: Vec<Law>,
    /// The name of every regime.
    pub names: Vec<String>,
    /// The regime at zero deflection and rate.
    pub nominal: usize,
    /// The element's guards.
    pub guards: Vec<LocalGuard>,
    /// Per regime, the guards it watches: (guard, direction, regime it switches to).
    pub watch: Vec<Vec<(usize, Direction, usize)>>,
    /// The thresholds of the guards: breakpoint velocities, a stop's clearance, 0 for a tyre.
    pub breakpoints: Vec<f64>,
}

impl Regimes {
    /// An element with one regime, `law`.
    fn one(law: Law) -> Regimes {
        Regimes {
            laws: vec![law],
            names: vec!["linear".into()],
            nominal: 0,
            guards: vec![],
            watch: vec![vec![]],
            breakpoints: vec![],
        }
    }
}

/// A law of stiffness `k` and damping `c` with no constant force.
fn linear(k: f64, c: f64) -> Law {
    Law { k, c, f: 0.0 }
}

/// The regimes, nominal regime, guards and transitions of element `i`.
pub(super) fn regimes(e: &ElementSpec, i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    match e.kind {
        ElementKind::Spring | ElementKind::AntiRollBar => Ok(Regimes::one(linear(
            finite_positive(f("stiffness"), e.stiffness, "stiffness [N/m]")?,
            0.0,
        ))),
        ElementKind::Damper => damper(e, i),
        ElementKind::BumpStop | ElementKind::ReboundStop => stop(e, i),
        ElementKind::Tyre => tyre(e, i),
        ElementKind::Seat => Ok(Regimes::one(linear(
            finite_positive(f("stiffness"), e.stiffness, "the cushion's stiffness [N/m]")?,
            finite_non_negative(f("damping"), e.damping, "the cushion's damping [N s/m]")?,
        ))),
        ElementKind::Friction => friction(e, i),
        ElementKind::Skyhook | ElementKind::Groundhook => hook(e, i),
    }
}

/// A sampled skyhook (groundhook): the setting (`a`, 1 on) is decided at each sample from the
/// signs of the hook point's velocity `p` and the extension rate `v`, and held until the
/// next; regime `4 a + 2 p + v` (`p`, `v` 1 where positive), named by the setting and the
/// signs it is at (`on+-`: on, though the signs now differ). The crossings of `p = 0` and
/// `v = 0` change the signs only; the clock (`<name>#sample`, zero at every sample instant)
/// sets the setting (formed for each mode, `declare.rs`).
fn sampled_hook(e: &ElementSpec, on: f64, off: f64, hz: f64) -> Regimes {
    let (mut laws, mut names, mut watch) = (Vec::new(), Vec::new(), Vec::new());
    for a in 0..2 {
        for p in 0..2 {
            for v in 0..2 {
                let r = 4 * a + 2 * p + v;
                laws.push(linear(0.0, if a == 1 { on } else { off }));
                names.push(hook_regime_name(a == 1, p, v));
                watch.push(vec![
                    (0, leaving(v), r - v + (1 - v)),
                    (1, leaving(p), r - 2 * p + 2 * (1 - p)),
                    // (the setting a sample gives is formed for each mode)
                    (2, Direction::Either, r),
                ]);
            }
        }
    }
    Regimes {
        laws,
        names,
        nominal: 0,
        guards: vec![
            hook_guard(e.name.clone(), GuardOn::Rate),
            hook_guard(format!("{}#hook", e.name), GuardOn::Hook),
            hook_guard(format!("{}#sample", e.name), GuardOn::Clock { hz }),
        ],
        watch,
        breakpoints: vec![0.0],
    }
}

/// A hook's guard `name` on `on` (sign 1, no offset).
fn hook_guard(name: String, on: GuardOn) -> LocalGuard {
    LocalGuard {
        name,
        on,
        sign: 1.0,
        offset: 0.0,
    }
}

/// The crossing that leaves a sign (`b` 1: positive, falling; 0: negative, rising).
fn leaving(b: usize) -> Direction {
    if b == 1 {
        Direction::Falling
    } else {
        Direction::Rising
    }
}

/// A hook regime's name: the setting, then the signs of the hook point's velocity `p` and
/// the extension rate `v` (1: positive), `on+-`.
fn hook_regime_name(on: bool, p: usize, v: usize) -> String {
    let sign = |b: usize| if b == 1 { '+' } else { '-' };
    format!("{}{}{}", if on { "on" } else { "off" }, sign(p), sign(v))
}

/// The regime a sample gives sampled element `e` in its regime `r`: the setting its rule
/// gives for the signs of `r` (a skyhook on where they agree, a groundhook where they differ).
pub(super) fn sampled(e: &Element, r: usize) -> usize {
    let (p, v) = ((r >> 1) & 1, r & 1);
    let on = (p == v) == (e.kind == ElementKind::Skyhook);
    4 * usize::from(on) + 2 * p + v
}

/// A skyhook's or groundhook's first held regime (`held-`, extension rate negative; `held+`
/// is the next). Its regimes below are `2 p + v` with `p`, `v` 1 where the hook point's
/// velocity and the extension rate are positive: `--`, `-+`, `+-`, `++`.
pub(super) const HELD: usize = 4;

/// An on-off skyhook (groundhook) damper. Between the hook point's velocity `p` and the
/// extension rate `v` the damping is `c_on` where `p v > 0` (`< 0` for a groundhook), `c_off`
/// elsewhere. A crossing of `p = 0` enters the held regime of the rate's sign: the damper
/// holds the hook point still with the force `H` that keeps `dp/dt = 0`, while `H` lies
/// between the two sides' forces; it leaves to the side whose force `H` reaches (guards
/// `<name>#release+` and `<name>#release-`, on `H` formed for each mode, `friction.rs`), at
/// once if `H` is already beyond on entry ([`Transition::Exit`]): a crossing.
fn hook(e: &ElementSpec, i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let on = finite_positive(f("c_on"), e.c_on, "the damping while on [N s/m]")?;
    let off = finite_non_negative(f("c_off"), e.c_off, "the damping while off [N s/m]")?;
    if off > on {
        return Err(bad(
            f("c_off"),
            format!(
                "= {} N s/m: the damping while off must be at most `c_on` ({} N s/m)",
                num(off),
                num(on)
            ),
        ));
    }
    let sky = e.kind == ElementKind::Skyhook;
    if let Some(hz) = e.sample_hz {
        if !(hz.is_finite() && hz > 0.0 && hz <= MAX_SAMPLE_HZ) {
            return Err(bad(
                f("sample_hz"),
                format!(
                    "= {} Hz: the controller's sample rate must be finite, > 0 and at most {MAX_SAMPLE_HZ:e} Hz",
                    num(hz)
                ),
            ));
        }
        return Ok(sampled_hook(e, on, off, hz));
    }
    // 2 p + v, p and v 1 where positive
    let base = |p: usize, v: usize| 2 * p + v;
    let mut laws = Vec::new();
    let mut names = Vec::new();
    let mut watch = Vec::new();
    for p in 0..2 {
        for v in 0..2 {
            let on_now = (p == v) == sky;
            laws.push(linear(0.0, if on_now { on } else { off }));
            names.push(hook_regime_name(on_now, p, v));
            watch.push(vec![
                (0, leaving(v), base(p, 1 - v)),
                (1, leaving(p), HELD + v),
            ]);
        }
    }
    for v in 0..2 {
        laws.push(linear(0.0, 0.0));
        names.push(if v == 1 { "held+" } else { "held-" }.into());
        watch.push(vec![
            (0, leaving(v), HELD + 1 - v),
            (2, Direction::Rising, base(1, v)),
            (3, Direction::Falling, base(0, v)),
        ]);
    }
    Ok(Regimes {
        laws,
        names,
        nominal: HELD,
        guards: vec![
            hook_guard(e.name.clone(), GuardOn::Rate),
            hook_guard(format!("{}#hook", e.name), GuardOn::Hook),
            hook_guard(format!("{}#release+", e.name), GuardOn::Holding),
            hook_guard(format!("{}#release-", e.name), GuardOn::Holding),
        ],
        watch,
        breakpoints: vec![0.0],
    })
}

/// A friction element's regime while its extension rate is negative (force `-force`).
pub(super) const SLIP_DOWN: usize = 0;
/// A friction element's regime while it sticks (the force that holds it, from the flow).
pub(super) const STICK: usize = 1;
/// A friction element's regime while its extension rate is positive (force `+force`).
pub(super) const SLIP_UP: usize = 2;

/// Coulomb friction: sliding either way against the motion, or sticking. It sticks when its
/// rate reaches zero, unless the force that would hold it is already beyond `static_force`
/// (then it slides on the other way; [`Transition::Exit`]); it breaks away when that force
/// reaches `static_force` (guards `<name>#breakaway+` and `<name>#breakaway-`, on the holding
/// force the assembly forms for each mode, `friction.rs`).
fn friction(e: &ElementSpec, i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let force = finite_positive(f("force"), e.force, "the sliding force [N]")?;
    let hold = match e.static_force {
        None => force,
        Some(s) if s.is_finite() && s >= force => s,
        Some(s) => {
            return Err(bad(
                f("static_force"),
                format!(
                    "{} N: the largest force a sticking element holds must be finite and at least `force` ({} N)",
                    num(s),
                    num(force)
                ),
            ));
        }
    };
    if force > 1e9 || hold > 1e9 {
        return Err(bad(
            f(if force > 1e9 { "force" } else { "static_force" }),
            format!(
                "{} N: a friction force is at most 1e9 N",
                num(force.max(hold))
            ),
        ));
    }
    let guard = |name: String, offset: f64| LocalGuard {
        name,
        on: if offset != 0.0 {
            GuardOn::Holding
        } else {
            GuardOn::Rate
        },
        sign: 1.0,
        offset,
    };
    Ok(Regimes {
        laws: vec![
            Law {
                k: 0.0,
                c: 0.0,
                f: -force,
            },
            linear(0.0, 0.0),
            Law {
                k: 0.0,
                c: 0.0,
                f: force,
            },
        ],
        names: vec!["slip-".into(), "stick".into(), "slip+".into()],
        nominal: STICK,
        // the rate's zero; the holding force minus and plus the static force
        guards: vec![
            guard(e.name.clone(), 0.0),
            guard(format!("{}#breakaway+", e.name), -hold),
            guard(format!("{}#breakaway-", e.name), hold),
        ],
        watch: vec![
            vec![(0, Direction::Rising, STICK)],
            vec![
                (1, Direction::Rising, SLIP_UP),
                (2, Direction::Falling, SLIP_DOWN),
            ],
            vec![(0, Direction::Falling, STICK)],
        ],
        breakpoints: vec![0.0],
    })
}

/// A damper's regimes: linear (`damping`), piecewise linear (`slopes` and `breakpoints`), or
/// through measured points (`table`).
fn damper(e: &ElementSpec, i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    if let Some(table) = &e.table {
        let given = [
            ("damping", e.damping.is_some()),
            ("slopes", e.slopes.is_some()),
            ("breakpoints", e.breakpoints.is_some()),
        ];
        if let Some((name, _)) = given.iter().find(|(_, g)| *g) {
            return Err(bad(
                f(name),
                "give either `table` or `damping` or `slopes` and `breakpoints`, not two of them",
            ));
        }
        let rows = match table {
            TableSpec::Rows(rows) => rows,
            TableSpec::File(name) => {
                return Err(bad(
                    f("table"),
                    format!(
                        "`{}`: a table file is read when its model file is loaded; here give the rows [[m/s, N], ...]",
                        crate::error::clip(name)
                    ),
                ));
            }
        };
        let (slopes, bps) = table_law(rows, i)?;
        return pwl_damper(e, &slopes, &bps, i);
    }
    match (&e.slopes, &e.breakpoints, e.damping) {
        (None, None, Some(_)) => Ok(Regimes::one(linear(
            0.0,
            finite_non_negative(f("damping"), e.damping, "damping [N s/m]")?,
        ))),
        (Some(slopes), Some(bps), None) => pwl_damper(e, slopes, bps, i),
        (Some(_), None, _) => Err(bad(
            f("breakpoints"),
            "required with `slopes`: the velocities between them [m/s], one fewer than the slopes",
        )),
        (None, Some(_), _) => Err(bad(f("slopes"), "required with `breakpoints` [N s/m]")),
        (Some(_), _, Some(_)) => Err(bad(
            f("damping"),
            "give either `damping` (linear) or `slopes` and `breakpoints`, not both",
        )),
        (None, None, None) => Err(bad(
            f("damping"),
            "required: `damping` [N s/m], or `slopes` [N s/m] and `breakpoints` [m/s], or `table` [[m/s, N], ...]",
        )),
    }
}

/// A bump or rebound stop: free, or engaged beyond its clearance from static (with
/// `stages`, in the stage whose travel it is beyond).
fn stop(e: &ElementSpec, i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let damping = || finite_non_negative(f("damping"), e.damping, "damping [N s/m]");
    let (stages, c) = match (&e.stages, e.stiffness, e.clearance) {
        (Some(rows), None, None) => {
            check_stages(rows, i)?;
            (rows.clone(), damping()?)
        }
        (Some(_), k, _) => {
            return Err(bad(
                f(if k.is_some() {
                    "stiffness"
                } else {
                    "clearance"
                }),
                "give either `stages` or `clearance` and `stiffness`, not both",
            ));
        }
        (None, ..) => {
            // in the order of the reference's table: stiffness, damping, clearance
            let k = finite_positive(f("stiffness"), e.stiffness, "stiffness [N/m]")?;
            let c = damping()?;
            let s = finite_positive(f("clearance"), e.clearance, "clearance from static [m]")?;
            (vec![[s, k]], c)
        }
    };
    let bump = e.kind == ElementKind::BumpStop;
    // the guard of a stage at travel s is d + s (bump) or d - s (rebound)
    let (side, into, out) = if bump {
        (1.0, Direction::Falling, Direction::Rising)
    } else {
        (-1.0, Direction::Rising, Direction::Falling)
    };
    let n = stages.len();
    let mut laws = vec![linear(0.0, 0.0)];
    for (j, &[s, k]) in stages.iter().enumerate() {
        // continuous at d = -side s: the constant grows by side (k - k_before) s
        let before = laws[j];
        laws.push(Law {
            k,
            c,
            f: before.f + side * (k - before.k) * s,
        });
    }
    let mut names = vec!["free".to_string()];
    names.extend((1..=n).map(|j| {
        if n == 1 {
            "engaged".to_string()
        } else {
            format!("engaged{j}")
        }
    }));
    let guards = (stages.iter().enumerate())
        .map(|(j, &[s, _])| LocalGuard {
            name: if n == 1 {
                e.name.clone()
            } else {
                format!("{}#{}", e.name, j + 1)
            },
            on: GuardOn::Deflection,
            sign: 1.0,
            offset: side * s,
        })
        .collect();
    let watch = (0..=n)
        .map(|r| {
            let mut w = Vec::new();
            if r < n {
                w.push((r, into, r + 1));
            }
            if r > 0 {
                w.push((r - 1, out, r - 1));
            }
            w
        })
        .collect();
    Ok(Regimes {
        laws,
        names,
        nominal: 0,
        guards,
        watch,
        breakpoints: stages.iter().map(|st| st[0]).collect(),
    })
}

/// The stages of the progressive stop `i` checked: 1 to [`MAX_STAGES`] rows of a travel
/// finite, > 0 and increasing strictly, and a stiffness finite and > 0.
fn check_stages(rows: &[[f64; 2]], i: usize) -> Result<()> {
    let f = |name: &str| format!("elements[{i}].{name}");
    if !(1..=MAX_STAGES).contains(&rows.len()) {
        return Err(bad(
            f("stages"),
            format!(
                "{} stages; give 1 to {MAX_STAGES} stages [travel m, stiffness N/m]",
                rows.len()
            ),
        ));
    }
    for (k, &[s, stiffness]) in rows.iter().enumerate() {
        let at = f(&format!("stages[{k}]"));
        if !(s.is_finite() && s > 0.0 && s <= 1e3) {
            return Err(bad(
                at,
                format!(
                    "travel {} m: a stage's travel from static must be finite, > 0 and at most 1000 m",
                    num(s)
                ),
            ));
        }
        if !(stiffness.is_finite() && stiffness > 0.0) {
            return Err(bad(
                at,
                format!(
                    "stiffness {} N/m: a stage's stiffness must be finite and > 0",
                    num(stiffness)
                ),
            ));
        }
        if k > 0 && s <= rows[k - 1][0] {
            return Err(bad(
                at,
                format!(
                    "travel {} m after {} m: the stages' travels must increase strictly",
                    num(s),
                    num(rows[k - 1][0])
                ),
            ));
        }
    }
    Ok(())
}

/// A tyre: in contact, or (unless `lift_off = false`) airborne.
fn tyre(e: &ElementSpec, i: usize) -> Result<Regimes> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let k = finite_positive(f("stiffness"), e.stiffness, "stiffness [N/m]")?;
    let c = finite_non_negative(f("damping"), e.damping, "damping [N s/m]")?;
    if e.lift_off == Some(false) {
        return Ok(Regimes::one(linear(k, c)));
    }
    // The offset (static compression) and the contact law's constant are set once the
    // static loads are known.
    Ok(Regimes {
        laws: vec![linear(k, c), linear(0.0, 0.0)],
        names: vec!["contact".into(), "airborne".into()],
        nominal: 0,
        guards: vec![LocalGuard {
            name: e.name.clone(),
            on: GuardOn::Deflection,
            sign: -1.0,
            offset: 0.0,
        }],
        watch: vec![
            vec![(0, Direction::Falling, 1)],
            vec![(0, Direction::Rising, 0)],
        ],
        breakpoints: vec![0.0],
    })
}

/// A damper with `slopes` between the velocities `bps`: one regime per slope, continuous
/// at the breakpoints, zero force at zero velocity.
fn pwl_damper(e: &ElementSpec, slopes: &[f64], bps: &[f64], i: usize) -> Result<Regimes> {
    check_pwl(slopes, bps, i)?;
    let n = slopes.len();
    let (laws, r0) = pwl_laws(slopes, bps);
    let guards = bps
        .iter()
        .enumerate()
        .map(|(k, &b)| LocalGuard {
            name: if n == 2 {
                e.name.clone()
            } else {
                format!("{}#{}", e.name, k + 1)
            },
            on: GuardOn::Rate,
            sign: 1.0,
            offset: -b,
        })
        .collect();
    let watch = (0..n)
        .map(|r| {
            let mut w = Vec::new();
            if r + 1 < n {
                w.push((r, Direction::Rising, r + 1));
            }
            if r > 0 {
                w.push((r - 1, Direction::Falling, r - 1));
            }
            w
        })
        .collect();
    Ok(Regimes {
        laws,
        names: pwl_names(bps),
        nominal: r0,
        guards,
        watch,
        breakpoints: bps.to_vec(),
    })
}

/// Largest share of the table's largest force that its force at zero velocity may differ
/// from zero by (rounding of the rows as typed).
const TABLE_ZERO_TOLERANCE: f64 = 1e-9;

/// The slopes and breakpoints of the damper table `rows` (`[velocity, force]`) of element `i`:
/// a slope per pair of neighbouring rows, the inner rows' velocities as breakpoints. Errors
/// name the row: too few or too many rows, a value not finite, velocities not increasing,
/// a force falling with velocity, a force at zero velocity not zero (or zero velocity
/// outside the table).
fn table_law(rows: &[[f64; 2]], i: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let row = |k: usize| f(&format!("table[{k}]"));
    let n = rows.len();
    if !(2..=MAX_SLOPES + 1).contains(&n) {
        return Err(bad(
            f("table"),
            format!(
                "{n} rows; give 2 to {} rows [velocity m/s, force N] (for many measured points, fit slopes with `jounce fit-damper`)",
                MAX_SLOPES + 1
            ),
        ));
    }
    for (k, &[v, force]) in rows.iter().enumerate() {
        if !(v.is_finite() && v.abs() <= 1e3 && force.is_finite()) {
            return Err(bad(
                row(k),
                format!(
                    "= [{}, {}]: the velocity must be finite and within 1000 m/s, the force finite",
                    num(v),
                    num(force)
                ),
            ));
        }
        if k > 0 && v <= rows[k - 1][0] {
            return Err(bad(
                row(k),
                format!(
                    "velocity {} m/s after {} m/s: the rows' velocities must increase strictly",
                    num(v),
                    num(rows[k - 1][0])
                ),
            ));
        }
    }
    let mut slopes = Vec::with_capacity(n - 1);
    for k in 1..n {
        let ([v0, f0], [v1, f1]) = (rows[k - 1], rows[k]);
        let s = (f1 - f0) / (v1 - v0);
        if !(s.is_finite() && s >= 0.0) {
            return Err(bad(
                row(k),
                format!(
                    "the force goes from {} N at {} m/s to {} N at {} m/s: a damper's force must not fall as the velocity rises",
                    num(f0),
                    num(v0),
                    num(f1),
                    num(v1)
                ),
            ));
        }
        slopes.push(s);
    }
    let (first, last) = (rows[0][0], rows[n - 1][0]);
    if first > 0.0 || last < 0.0 {
        return Err(bad(
            f("table"),
            format!(
                "its velocities run from {} to {} m/s: a damper's table must reach zero velocity, where its force is zero",
                num(first),
                num(last)
            ),
        ));
    }
    // the row at or below zero velocity, and the force interpolated at zero
    let k = rows[..n - 1].iter().rposition(|r| r[0] <= 0.0).unwrap_or(0);
    let at_zero = rows[k][1] - slopes[k] * rows[k][0];
    let largest = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    if at_zero.abs() > TABLE_ZERO_TOLERANCE * largest {
        return Err(bad(
            row(if rows[k][0] == 0.0 { k } else { k + 1 }),
            format!(
                "the force at zero velocity (between rows {k} and {}) is {} N: a damper's force is zero at zero velocity (add the row [0.0, 0.0], or shift the forces)",
                k + 1,
                num(at_zero)
            ),
        ));
    }
    let bps = rows[1..n - 1].iter().map(|r| r[0]).collect();
    Ok((slopes, bps))
}

/// The slopes and breakpoints of element `i` checked: 1 to [`MAX_SLOPES`] finite slopes
/// >= 0, one fewer finite breakpoints within 1000 m/s, strictly increasing.
fn check_pwl(slopes: &[f64], bps: &[f64], i: usize) -> Result<()> {
    let f = |name: &str| format!("elements[{i}].{name}");
    let n = slopes.len();
    if n == 0 || n > MAX_SLOPES {
        return Err(bad(
            f("slopes"),
            format!("{n} slopes; give 1 to {MAX_SLOPES}"),
        ));
    }
    if bps.len() + 1 != n {
        return Err(bad(
            f("breakpoints"),
            format!(
                "{} breakpoints for {n} slopes; there must be one fewer breakpoints than slopes",
                bps.len()
            ),
        ));
    }
    for (k, &c) in slopes.iter().enumerate() {
        if !(c.is_finite() && c >= 0.0) {
            return Err(bad(
                f(&format!("slopes[{k}]")),
                format!("= {c}: must be finite and >= 0 [N s/m]"),
            ));
        }
    }
    for (k, &v) in bps.iter().enumerate() {
        if !(v.is_finite() && v.abs() <= 1e3) {
            return Err(bad(
                f(&format!("breakpoints[{k}]")),
                format!("= {v}: must be finite and within 1000 m/s"),
            ));
        }
        if k > 0 && v <= bps[k - 1] {
            return Err(bad(
                f(&format!("breakpoints[{k}]")),
                "breakpoints must increase strictly",
            ));
        }
    }
    Ok(())
}

/// The slopes \[N s/m\] and breakpoints \[m/s\] of damper `e` (element `i` of its model):
/// those it was given, or those of its `table` of points; `None` for a linear damper (or
/// another kind). Errors as the model's check gives them (a table file not yet read is one).
pub fn damper_slopes(e: &ElementSpec, i: usize) -> Result<Option<(Vec<f64>, Vec<f64>)>> {
    if e.kind != ElementKind::Damper {
        return Ok(None);
    }
    match (&e.table, &e.slopes, &e.breakpoints) {
        (Some(TableSpec::Rows(rows)), _, _) => table_law(rows, i).map(Some),
        (Some(TableSpec::File(_)), _, _) => damper(e, i).map(|_| None),
        (None, Some(s), Some(b)) => Ok(Some((s.clone(), b.clone()))),
        _ => Ok(None),
    }
}

/// The force at extension rate `v` \[m/s\] of a damper with `slopes` between `breakpoints`
/// (a model file's fields, as checked there): the law of the regime holding `v`, as the
/// assembled damper has it. NaN unless there is one slope more than breakpoints.
pub fn damper_force(slopes: &[f64], breakpoints: &[f64], v: f64) -> f64 {
    if slopes.len() != breakpoints.len() + 1 {
        return f64::NAN;
    }
    let (laws, _) = pwl_laws(slopes, breakpoints);
    let r = breakpoints.iter().filter(|&&b| b <= v).count();
    laws[r].c * v + laws[r].f
}

/// The laws of a piecewise-linear damper and the regime holding v = 0. Regime r holds
/// `b[r-1] <= v < b[r]`; the one holding v = 0 has zero offset, and the others follow by
/// continuity at the breakpoints, outwards.
fn pwl_laws(slopes: &[f64], bps: &[f64]) -> (Vec<Law>, usize) {
    let n = slopes.len();
    let r0 = bps.iter().filter(|&&b| b <= 0.0).count();
    let mut laws = vec![linear(0.0, 0.0); n];
    laws[r0].c = slopes[r0];
    for r in r0 + 1..n {
        // continuity at b[r-1]
        let b = bps[r - 1];
        laws[r] = Law {
            k: 0.0,
            c: slopes[r],
            f: laws[r - 1].f + (slopes[r - 1] - slopes[r]) * b,
        };
    }
    for r in (0..r0).rev() {
        let b = bps[r];
        laws[r] = Law {
            k: 0.0,
            c: slopes[r],
            f: laws[r + 1].f + (slopes[r + 1] - slopes[r]) * b,
        };
    }
    (laws, r0)
}

/// The regime names of a damper with breakpoints `bps`: regimes below zero velocity are
/// compression, above rebound, numbered outwards when a side has more than one.
fn pwl_names(bps: &[f64]) -> Vec<String> {
    let n = bps.len() + 1;
    let below: Vec<usize> = (0..n).filter(|&r| r < n - 1 && bps[r] <= 0.0).collect();
    let above: Vec<usize> = (0..n).filter(|&r| r > 0 && bps[r - 1] >= 0.0).collect();
    (0..n)
        .map(|r| {
            if let Some(k) = below.iter().rev().position(|&q| q == r) {
                if below.len() == 1 {
                    "compression".into()
                } else {
                    format!("compression{}", k + 1)
                }
            } else if let Some(k) = above.iter().position(|&q| q == r) {
                if above.len() == 1 {
                    "rebound".into()
                } else {
                    format!("rebound{}", k + 1)
                }
            } else {
                "centre".into()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table's slopes are the slopes between its rows and its breakpoints the inner rows'
    /// velocities; a force at zero velocity off zero only by the rounding of the rows as typed
    /// is zero.
    #[test]
    fn a_table_is_the_slopes_between_its_rows() {
        let rows = [
            [-0.2, -240.0],
            [-0.1, -180.0],
            [0.0, 0.0],
            [0.15, 675.0],
            [0.3, 900.0],
        ];
        let (slopes, bps) = table_law(&rows, 0).unwrap();
        let want = [600.0, 1800.0, 4500.0, 1500.0];
        for (s, w) in slopes.iter().zip(want) {
            assert!((s - w).abs() <= 1e-12 * w, "{slopes:?}");
        }
        assert_eq!(bps, [-0.1, 0.0, 0.15]);
        // 0.3 and 0.7 times 1234.5, each rounded: zero at zero only to rounding
        let (slopes, bps) = table_law(&[[-0.3, -370.35], [0.7, 864.15]], 0).unwrap();
        assert!(
            (slopes[0] - 1234.5).abs() < 1e-9 && bps.is_empty(),
            "{slopes:?}"
        );
        // an offset of a millionth of the force is not rounding
        assert!(table_law(&[[-0.3, -370.35], [0.7, 864.151]], 0).is_err());
    }
}
