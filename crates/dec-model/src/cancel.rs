//! Cooperative cancellation of long computations (a chart's cells, a simulation's rows).
//!
//! A [`Cancel`] token is shared between the party that may stop a computation (a server
//! whose client sent a newer request) and the computation, which calls [`Cancel::check`]
//! once per unit of work (a chart cell, a simulated row) and returns [`Cancelled`] as soon
//! as the token is cancelled. The functions that take a token are `_with_cancel` variants
//! of the plain ones, which behave exactly as before (they pass [`Cancel::never`]).
//!
//! The token also counts the units that passed the check ([`Cancel::units_done`]), so a
//! caller (or a test) can tell how much of a cancelled computation was done, and may cap
//! them ([`Cancel::limit_units`]): a check past the cap fails as a cancellation does.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// The computation was stopped by its [`Cancel`] token before it finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the computation was cancelled before it finished")]
pub struct Cancelled;

#[derive(Debug)]
struct Inner {
    stop: AtomicBool,
    done: AtomicU64,
    limit: AtomicU64,
}

impl Default for Inner {
    fn default() -> Self {
        Self {
            stop: AtomicBool::new(false),
            done: AtomicU64::new(0),
            limit: AtomicU64::new(u64::MAX),
        }
    }
}

/// A shared cancellation flag with a counter of the units of work done (module docs).
/// Clones share the flag and the counter.
///
/// ```
/// use dec_model::cancel::{Cancel, Cancelled};
///
/// let token = Cancel::new();
/// assert_eq!(token.check(), Ok(()));
/// token.cancel();
/// assert_eq!(token.check(), Err(Cancelled));
/// assert_eq!(token.units_done(), 1);
/// ```
#[derive(Debug, Clone, Default)]
pub struct Cancel {
    inner: Arc<Inner>,
}

impl Cancel {
    /// A token not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// A token nobody cancels (what the plain functions pass).
    pub fn never() -> Self {
        Self::default()
    }

    /// Asks the computations holding this token to stop.
    pub fn cancel(&self) {
        self.inner.stop.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.inner.stop.load(Ordering::Relaxed)
    }

    /// Called by a computation before each unit of work: `Err(Cancelled)` once the token is
    /// cancelled or its limit is reached ([`Cancel::limit_units`]), else `Ok(())`,
    /// counting the unit.
    pub fn check(&self) -> Result<(), Cancelled> {
        self.check_units(1)
    }

    /// [`Cancel::check`] for `n` units of work at once (a block of cells decided
    /// together): `Err(Cancelled)` once the token is cancelled or when the `n` units
    /// would pass its limit, else counts all `n`.
    pub fn check_units(&self, n: u64) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            return Err(Cancelled);
        }
        let limit = self.inner.limit.load(Ordering::Relaxed);
        let done = self.inner.done.load(Ordering::Relaxed);
        if done.saturating_add(n) > limit {
            return Err(Cancelled);
        }
        self.inner.done.fetch_add(n, Ordering::Relaxed);
        Ok(())
    }

    /// Caps the work: once `limit` units in all have passed [`Cancel::check`], further
    /// checks return `Err(Cancelled)` without the token being cancelled
    /// ([`Cancel::is_exhausted`] tells the two apart). A server bounds a request so.
    pub fn limit_units(&self, limit: u64) {
        self.inner.limit.store(limit, Ordering::Relaxed);
    }

    /// Whether a check was refused by the limit of [`Cancel::limit_units`] (the next unit
    /// would pass it).
    pub fn is_exhausted(&self) -> bool {
        self.inner.done.load(Ordering::Relaxed) >= self.inner.limit.load(Ordering::Relaxed)
    }

    /// The units of work that passed [`Cancel::check`] so far.
    pub fn units_done(&self) -> u64 {
        self.inner.done.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Clones share the flag and the count; a cancelled token stops counting.
    #[test]
    fn clones_share_the_flag_and_the_count() {
        let a = Cancel::new();
        let b = a.clone();
        for _ in 0..3 {
            b.check().unwrap();
        }
        b.check_units(4).unwrap();
        assert_eq!(a.units_done(), 7);
        assert!(!b.is_cancelled());
        a.cancel();
        assert!(b.is_cancelled());
        assert_eq!(b.check(), Err(Cancelled));
        assert_eq!(b.check_units(5), Err(Cancelled));
        assert_eq!(a.units_done(), 7);
        assert!(!Cancel::never().is_cancelled());
    }

    /// A limited token lets `limit` units pass, then refuses without being cancelled.
    #[test]
    fn a_limit_refuses_the_unit_past_it() {
        let token = Cancel::new();
        token.check_units(2).unwrap();
        token.limit_units(5);
        assert!(!token.is_exhausted());
        assert_eq!(token.check_units(4), Err(Cancelled));
        token.check_units(3).unwrap();
        assert!(token.is_exhausted());
        assert_eq!(token.check(), Err(Cancelled));
        assert_eq!(token.units_done(), 5);
        assert!(!token.is_cancelled());
    }
}
