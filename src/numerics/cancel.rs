//! Cancellation of a long computation: a [`Cancel`] token that its owner cancels
//! (or that expires at a deadline), and [`check`], which the library's long loops
//! call (the numerical engine every [`CHECK_EVERY`] solver steps, a sweep per chunk
//! of points, the advisor per round, a least-squares fit per iteration) and which
//! fails with [`Cancelled`] once the token installed on the thread is cancelled.
//!
//! The token is installed by the caller around a computation with [`scope`], on the
//! calling thread only: a thread-local "current token", not an argument. The
//! numerical engine's metrics are reached from dozens of queries through the same
//! functions the command line calls, and an argument would have to pass through
//! every one of them. The token is scoped (installed for one closure and put back
//! after it, even on a panic) and only the caller installs it, so no state outlives
//! the computation: the library still keeps no global state. Rayon's workers do not
//! inherit a thread-local, so the places that hand work to them wrap it with
//! [`carried`], which installs the caller's token on the worker for that work.
//!
//! Without a token installed (the command line, the Python package) [`check`] is
//! always `Ok` and nothing else changes: results are the same bit for bit. Its cost
//! is a thread-local read and a relaxed atomic load, made per chunk or per
//! thousand steps, never per arithmetic operation.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Solver steps between two [`check`]s of a numerical run: well under a millisecond.
pub const CHECK_EVERY: u64 = 1024;

/// A computation's cancellation: cancelled by [`Cancel::cancel`], by its deadline,
/// or with its parent. Clones share the state.
#[derive(Debug, Clone, Default)]
pub struct Cancel {
    inner: Arc<Inner>,
}

#[derive(Debug, Default)]
struct Inner {
    cancelled: AtomicBool,
    deadline: Option<Instant>,
    parent: Option<Cancel>,
}

impl Cancel {
    /// A token that is cancelled only by [`Cancel::cancel`].
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// A token cancelled with this one, by its own [`Cancel::cancel`], or at `deadline`.
    pub fn child(&self, deadline: Option<Instant>) -> Cancel {
        Cancel {
            inner: Arc::new(Inner {
                cancelled: AtomicBool::new(false),
                deadline,
                parent: Some(self.clone()),
            }),
        }
    }

    /// Cancel the token (and its children).
    pub fn cancel(&self) {
        self.inner.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether the token, its deadline or a parent says stop.
    pub fn is_cancelled(&self) -> bool {
        let inner = &self.inner;
        inner.cancelled.load(Ordering::Relaxed)
            || inner.deadline.is_some_and(|d| Instant::now() >= d)
            || inner.parent.as_ref().is_some_and(Cancel::is_cancelled)
    }
}

/// The error of a computation stopped by its token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the computation was cancelled")
    }
}

impl std::error::Error for Cancelled {}

thread_local! {
    static CURRENT: RefCell<Option<Cancel>> = const { RefCell::new(None) };
}

/// Puts the thread's previous token back when dropped, also on a panic.
struct Restore(Option<Cancel>);

impl Drop for Restore {
    fn drop(&mut self) {
        let previous = self.0.take();
        CURRENT.with(|c| *c.borrow_mut() = previous);
    }
}

/// Run `work` with `token` as this thread's current token (none: no cancellation),
/// then put the previous one back.
pub fn scope<R>(token: Option<&Cancel>, work: impl FnOnce() -> R) -> R {
    let previous = CURRENT.with(|c| c.replace(token.cloned()));
    let _restore = Restore(previous);
    work()
}

/// This thread's current token.
pub fn current() -> Option<Cancel> {
    CURRENT.with(|c| c.borrow().clone())
}

/// `Err(Cancelled)` once this thread's current token is cancelled; `Ok` without one.
pub fn check() -> Result<(), Cancelled> {
    CURRENT.with(|c| match &*c.borrow() {
        Some(token) if token.is_cancelled() => Err(Cancelled),
        _ => Ok(()),
    })
}

/// `work` as a function that runs under the token current here, on whichever
/// thread calls it: for the closures handed to rayon's workers.
pub fn carried<A, R>(work: impl Fn(A) -> R + Send + Sync) -> impl Fn(A) -> R + Send + Sync {
    let token = current();
    move |a| scope(token.as_ref(), || work(a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_fails_only_under_a_cancelled_token() {
        assert_eq!(check(), Ok(()));
        let token = Cancel::new();
        scope(Some(&token), || {
            assert_eq!(check(), Ok(()));
            token.cancel();
            assert_eq!(check(), Err(Cancelled));
            // Another scope inside puts this one back after it.
            scope(None, || assert_eq!(check(), Ok(())));
            assert_eq!(check(), Err(Cancelled));
        });
        assert_eq!(check(), Ok(()));
    }

    #[test]
    fn a_child_stops_with_its_parent_or_its_deadline() {
        let parent = Cancel::new();
        let child = parent.child(None);
        assert!(!child.is_cancelled());
        parent.cancel();
        assert!(child.is_cancelled());
        let expired = Cancel::new().child(Some(Instant::now()));
        assert!(expired.is_cancelled());
        let sibling = Cancel::new();
        sibling.child(None).cancel();
        assert!(!sibling.is_cancelled(), "a child's cancel leaves its parent");
    }

    #[test]
    fn a_carried_closure_sees_the_token_on_another_thread() {
        let token = Cancel::new();
        token.cancel();
        let work = scope(Some(&token), || carried(|()| check()));
        assert_eq!(
            std::thread::scope(|s| s.spawn(|| work(())).join().unwrap()),
            Err(Cancelled)
        );
        assert_eq!(std::thread::scope(|s| s.spawn(check).join().unwrap()), Ok(()));
    }
}
