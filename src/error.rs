//! The one error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong in jounce, with the numbers needed to act on it.
///
/// Stopping on a terminal event or on detected Zeno behaviour is *not* an error: those are
/// [`StopReason`](crate::StopReason)s of a successful run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A solver, analysis or study option is out of its valid range.
    ///
    /// `name` is the option's identifier, as the Rust API and the Python package spell it
    /// (`freq_hz`, `f_min/f_max` for either of two); `why` names other options as `{t_end}`.
    /// Each front end renders both with [`Error::render`]: the command line as its flags
    /// (`--freq-hz`), Python as its keywords. This `Display` shows identifiers in backticks.
    #[error(
        "invalid option `{name}` = {value}: {}",
        spell_text(why, Spelling::Api)
    )]
    InvalidOption {
        /// The option's identifier (see above).
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What the option must satisfy; other options as `{identifier}`.
        why: &'static str,
    },

    /// A physical model parameter is out of its valid range.
    #[error("invalid parameter `{name}` = {value}: {why}")]
    InvalidParameter {
        /// Name of the parameter (the serde field name where there is one).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the parameter must satisfy.
        why: &'static str,
    },

    /// A model description (a model file, a builder call) is invalid; `field` is the path of
    /// the offending entry, for example `elements[2].stiffness`, with the file's line where
    /// known.
    #[error("invalid model: `{field}`: {why}")]
    InvalidModel {
        /// Where: the field's path (and line).
        field: String,
        /// What is wrong and what is expected.
        why: String,
    },

    /// A state component is NaN or infinite (initial state, or produced by the model).
    #[error(
        "non-finite state component x[{index}] = {value} at t = {t}; check the initial state and the model's flow"
    )]
    NonFiniteState {
        /// Time at which the state was found non-finite.
        t: f64,
        /// Index of the first non-finite component.
        index: usize,
        /// The non-finite value.
        value: f64,
    },

    /// The adaptive step size underflowed to (nearly) zero near `t = 0`: the error estimate
    /// cannot be met by any step; the problem is stiff or singular there.
    #[error(
        "step size underflow at t = {t} (h = {h:e}): the problem is stiff or singular there; loosen rtol/atol or check the model"
    )]
    StepSizeUnderflow {
        /// Time of the failed step.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },

    /// The step the tolerances ask for is below the spacing of `f64` values at `t`, so time
    /// itself cannot advance by it.
    #[error(
        "the step h = {h:e} needed at t = {t} is below the resolution of t (f64 spacing {ulp:e} s there); start the time axis near 0 (t0 = 0) or loosen rtol"
    )]
    StepBelowTimeResolution {
        /// Time of the failed step.
        t: f64,
        /// The step size asked for.
        h: f64,
        /// The spacing of `f64` values at `t`.
        ulp: f64,
    },

    /// The run needed more steps than its budget.
    #[error(
        "step budget of {max_steps} steps used up at t = {t}; raise `max_steps` (CLI: --max-steps) or loosen the tolerances"
    )]
    MaxStepsReached {
        /// Time reached.
        t: f64,
        /// The limit that was hit.
        max_steps: usize,
    },

    /// A fixed-step integrator would need more steps than its budget to reach the end time;
    /// reported before any work is done.
    #[error(
        "reaching t = {t_stop} from t = {t} with steps of {h:e} s takes about {needed:e} steps, more than the budget of {max_steps}; raise `max_steps` (CLI: --max-steps), shorten the run, or check the model's time scales"
    )]
    StepBudget {
        /// Time of the check.
        t: f64,
        /// The end time asked for.
        t_stop: f64,
        /// The step size.
        h: f64,
        /// Steps needed.
        needed: f64,
        /// The budget.
        max_steps: usize,
    },

    /// A run whose result needs it in full stopped before its end time (at a Zeno point, in
    /// chattering or on a sliding surface).
    #[error("the {what} stopped before its end time, at t = {t} s: {reason}")]
    RunStopped {
        /// What ran (`ride`).
        what: &'static str,
        /// Where it stopped \[s\].
        t: f64,
        /// Why (the stop reason).
        reason: String,
    },

    /// Resets kept landing on further switching surfaces at one instant.
    #[error(
        "event chain at t = {t} did not settle after {links} resets landing on further switching surfaces; check the model's resets"
    )]
    EventChain {
        /// The instant.
        t: f64,
        /// Links of the chain processed.
        links: usize,
    },

    /// Events kept firing without time advancing (with the Zeno guard off).
    #[error(
        "{events} events at t = {t} without time advancing; the events accumulate there (turn the Zeno guard on to stop at the accumulation point)"
    )]
    Stalled {
        /// The instant.
        t: f64,
        /// Consecutive events without progress.
        events: usize,
    },

    /// The model handed to the exact integrator is not piecewise linear as it claims.
    #[error(
        "model inconsistency in mode {mode}: {what} differs from its piecewise-linear description by {mismatch:e}; the flow/guard and the matrices must describe the same system"
    )]
    InconsistentModel {
        /// The mode, formatted with `Debug`.
        mode: String,
        /// What disagreed (`flow` or `guard`).
        what: &'static str,
        /// Largest relative mismatch found.
        mismatch: f64,
    },

    /// A linear-algebra step failed (eigendecomposition, inverse, matrix exponential).
    #[error("linear algebra failure in mode {mode}: {what}")]
    LinearAlgebra {
        /// The mode, formatted with `Debug`.
        mode: String,
        /// What failed.
        what: &'static str,
    },

    /// The run was stopped from outside ([`crate::cancel::request`]: a Python
    /// `KeyboardInterrupt`).
    #[error("interrupted: the run was cancelled")]
    Cancelled,

    /// A steady-state computation did not settle.
    #[error(
        "steady state not reached after {periods} periods (relative change {residual:e} > {tol:e}): the response may not repeat with the input's period (subharmonic, quasi-periodic or chaotic; a simulation of the point shows it), or the system may be undamped"
    )]
    SteadyStateNotConverged {
        /// Periods integrated.
        periods: usize,
        /// Relative change of the periodic state over the last period.
        residual: f64,
        /// The requested tolerance.
        tol: f64,
    },

    /// A point of a sweep or study failed (which point, and why).
    #[error("at {point}: {source}")]
    AtPoint {
        /// The point: its swept value and its place (`f_hz = 12.5 (point 3 of 100)`).
        point: String,
        /// What went wrong there.
        source: Box<Error>,
    },

    /// Parts of a sharded study do not make one whole (missing, repeated or foreign parts,
    /// an altered file).
    #[error("cannot merge {}: {why}", shown(.path))]
    Shard {
        /// The part (or output) concerned.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },

    /// A parameter or model file could not be read or understood.
    #[error("cannot read {}: {why}", shown(.path))]
    Config {
        /// The file.
        path: PathBuf,
        /// Parser message (names the field where the parser can).
        why: String,
    },

    /// An input/output operation failed.
    #[error("cannot write {}: {source}", shown(.path))]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// A figure could not be drawn.
    #[error("cannot draw figure {}: {why}", shown(.path))]
    Plot {
        /// The output file.
        path: PathBuf,
        /// The backend's message.
        why: String,
    },
}

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Check that a value is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            why: "must be finite and > 0",
        })
    }
}

/// How a front end spells the options an [`Error`] names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spelling {
    /// The library's own: the identifier (`freq_hz`), quoted in backticks inside a text.
    Api,
    /// The command line's flags: `--freq-hz`.
    Flag,
    /// Python keyword arguments: `freq_hz` (`from_` for `from`, a Python keyword).
    Keyword,
}

/// An option identifier as `how` spells it. Identifiers are lower-case words joined by `_`;
/// `a/b` names either of two. A name that is no identifier (`NAME`, a flag already,
/// `scan_step.fraction`) is shown as it is.
pub fn spell(name: &str, how: Spelling) -> String {
    if !name.split('/').all(is_identifier) {
        return name.to_string();
    }
    name.split('/')
        .map(|w| match how {
            Spelling::Api => w.to_string(),
            Spelling::Flag => format!("--{}", w.replace('_', "-")),
            Spelling::Keyword if w == "from" => "from_".to_string(),
            Spelling::Keyword => w.to_string(),
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// Whether `w` is an option identifier: a lower-case letter, then lower-case letters, digits
/// and `_`.
fn is_identifier(w: &str) -> bool {
    w.starts_with(|c: char| c.is_ascii_lowercase())
        && w.chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// A message text of the library's with every `{identifier}` spelled as `how` asks
/// ([`spell`]; in backticks for [`Spelling::Api`]). Only the crate's own constant texts carry
/// such markers; text quoted from the user never goes through here.
fn spell_text(text: &str, how: Spelling) -> String {
    let mut out = String::with_capacity(text.len() + 16);
    let mut rest = text;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let tail = &rest[open + 1..];
        match tail.find('}') {
            Some(close) if tail[..close].split('/').all(is_identifier) => {
                let word = &tail[..close];
                match how {
                    Spelling::Api => {
                        out.push('`');
                        out.push_str(word);
                        out.push('`');
                    }
                    _ => out.push_str(&spell(word, how)),
                }
                rest = &tail[close + 1..];
            }
            _ => {
                out.push('{');
                rest = tail;
            }
        }
    }
    out.push_str(rest);
    out
}

impl Error {
    /// The message with the options it names spelled as a front end shows them: the
    /// command line renders [`Spelling::Flag`] (`--freq-hz`), the Python package
    /// [`Spelling::Keyword`]. Every other message is its `Display`.
    pub fn render(&self, how: Spelling) -> String {
        match self {
            Error::InvalidOption { name, value, why } => format!(
                "invalid option `{}` = {value}: {}",
                spell(name, how),
                spell_text(why, how)
            ),
            Error::AtPoint { point, source } => format!("at {point}: {}", source.render(how)),
            e => e.to_string(),
        }
    }
}

/// Check that a value is finite and non-negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            why: "must be finite and >= 0",
        })
    }
}

/// Check a solver or analysis option that must be finite and strictly positive.
pub(crate) fn positive_option(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidOption {
            name,
            value: format!("{value}"),
            why: "must be finite and > 0",
        })
    }
}

/// Check a count option that must be at least 1.
pub(crate) fn nonzero_count(name: &'static str, value: usize) -> Result<usize> {
    if value >= 1 {
        Ok(value)
    } else {
        Err(Error::InvalidOption {
            name,
            value: "0".into(),
            why: "must be >= 1",
        })
    }
}

/// A path as messages show it: at most about 200 characters ([`clip`]).
fn shown(path: &std::path::Path) -> String {
    clip(&path.display().to_string())
}

// Messages: user input clipped, numbers as typed, a TOML parser's error on one line.

/// A TOML parser's error on one line: its message, then the line number and (clipped) the
/// line it points at, instead of the parser's multi-line picture.
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let msg = one_line(e.message());
    match e.span() {
        Some(span) => {
            let line_no = text[..span.start.min(text.len())].matches('\n').count();
            let line = text.lines().nth(line_no).unwrap_or("").trim();
            format!("{msg} (line {}: `{}`)", line_no + 1, clip(line))
        }
        None => msg,
    }
}

/// A message on one line with every `quoted` span clipped ([`clip`]): user input quoted in a
/// parser's message is cut, the message's own words (lists of valid names) are not.
pub fn one_line(msg: &str) -> String {
    let flat = msg.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut out = String::with_capacity(flat.len().min(4096));
    for (i, part) in flat.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        if i % 2 == 1 {
            out.push_str(&clip(part));
        } else {
            out.push_str(part);
        }
    }
    clip_long(&out)
}

/// A whole message cut, at a word boundary, to at most about 1000 characters.
fn clip_long(s: &str) -> String {
    cut(s, 1000, true)
}

/// `s` cut to its first `max` characters (back to the last space if `at_word`), with the
/// full length said; `s` itself when it is no longer.
fn cut(s: &str, max: usize, at_word: bool) -> String {
    let count = s.chars().count();
    if count <= max {
        return s.to_string();
    }
    let head: String = s.chars().take(max).collect();
    let end = if at_word {
        head.rfind(' ').unwrap_or(head.len())
    } else {
        head.len()
    };
    format!("{}... ({count} characters)", &head[..end])
}

/// A number as a message shows it: as typed for ordinary magnitudes, in exponent form for
/// very large or very small ones (`1e300`, `5e-324`, not three hundred digits).
pub fn shown_num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// At most about 200 characters of user input, for messages.
pub fn clip(s: &str) -> String {
    cut(s, 200, false)
}

#[cfg(test)]
mod spelling_tests {
    use super::*;

    #[test]
    fn each_front_end_spells_the_identifiers_its_own_way() {
        assert_eq!(spell("freq_hz", Spelling::Flag), "--freq-hz");
        assert_eq!(spell("freq_hz", Spelling::Keyword), "freq_hz");
        assert_eq!(spell("f_min/f_max", Spelling::Flag), "--f-min/--f-max");
        assert_eq!(spell("from/to", Spelling::Keyword), "from_/to");
        // Names that are no identifiers are shown as they are.
        for other in ["NAME", "--out", "scan_step.fraction", "", "2x"] {
            for how in [Spelling::Api, Spelling::Flag, Spelling::Keyword] {
                assert_eq!(spell(other, how), other);
            }
        }
        let why = "at most {t_end}; raise {max_rows} (not {NAME}, {} or {a b})";
        assert_eq!(
            spell_text(why, Spelling::Flag),
            "at most --t-end; raise --max-rows (not {NAME}, {} or {a b})"
        );
        assert_eq!(
            spell_text(why, Spelling::Api),
            "at most `t_end`; raise `max_rows` (not {NAME}, {} or {a b})"
        );
        let e = Error::InvalidOption {
            name: "dt",
            value: "5".into(),
            why: "must be at most {t_end}",
        };
        assert_eq!(
            e.to_string(),
            "invalid option `dt` = 5: must be at most `t_end`"
        );
        assert_eq!(
            e.render(Spelling::Flag),
            "invalid option `--dt` = 5: must be at most --t-end"
        );
        assert_eq!(
            e.render(Spelling::Keyword),
            "invalid option `dt` = 5: must be at most t_end"
        );
    }
}
