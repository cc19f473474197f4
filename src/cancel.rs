//! Interrupting runs from outside them: a Python `KeyboardInterrupt`, a stop button.
//!
//! [`request`] makes every run of this process end with
//! [`Error::Cancelled`](crate::error::Error::Cancelled) (each point of a parallel sweep
//! included) at its next check, so the caller gets control back within a few milliseconds of
//! work. The checks: each step of the step loop, each block of a random road's synthesis, and
//! each track of a vehicle's assembly (a track of a long road profile is converted to time
//! knot by knot). The flag is one for the whole process: [`Guard`] clears it when the first of
//! several concurrent callers starts and when the last one ends, and a request stops every run
//! then in flight.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static ACTIVE: AtomicUsize = AtomicUsize::new(0);

/// Ask every run in flight to stop at its next step.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Whether a stop has been asked for (and not yet cleared).
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Cancelled)` once a stop has been asked for: the step loop's check.
pub(crate) fn check() -> crate::error::Result<()> {
    if requested() {
        Err(crate::error::Error::Cancelled)
    } else {
        Ok(())
    }
}

/// A caller's claim on runs that may be cancelled: the first claim of a quiet process clears
/// an old request, and so does the last claim's end (a request never outlives the runs it
/// stopped, so work done outside any claim, such as checking a model, is never refused as
/// cancelled); the flag stays as it is while any claim is held.
#[derive(Debug)]
pub struct Guard(());

impl Guard {
    /// Claim (clearing a stale request when no other claim is held).
    pub fn new() -> Guard {
        if ACTIVE.fetch_add(1, Ordering::AcqRel) == 0 {
            REQUESTED.store(false, Ordering::Relaxed);
        }
        Guard(())
    }
}

impl Default for Guard {
    fn default() -> Self {
        Guard::new()
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if ACTIVE.fetch_sub(1, Ordering::AcqRel) == 1 {
            REQUESTED.store(false, Ordering::Relaxed);
        }
    }
}
