//! The stop signals (SIGINT, SIGTERM), taken by one thread of the process.
//!
//! rustdds 0.15's event loops end on any error of their `poll`, `EINTR`
//! included: a signal handler that runs on one of its threads while it
//! waits ends that participant's DDS for good — the node goes on, but
//! hears and sends nothing more (a recorder stopped with Ctrl-C lost what
//! was still arriving; a node's last `/diagnostics` report did not go out).
//! So [`route_stop_signals`], called first in `main` before any thread
//! starts, blocks the stop signals in the main thread — every thread
//! started after it inherits the mask — and one thread of its own takes
//! them with `sigwait(3)`: no handler ever interrupts another thread. The
//! flags registered with [`stop_on_signals`] are set when one arrives; a
//! signal that no flag waits for ends the process as it would have ended
//! anyway (the default action). A process that never routes (a library
//! user) gets signal handlers that set the flags, as before.
//!
//! Children started with `std::process::Command` begin with an empty
//! signal mask (the standard library resets it), so the mask does not
//! leak into them.

use crate::RosError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// The signals a node stops on.
pub const STOP_SIGNALS: [libc::c_int; 2] = [libc::SIGINT, libc::SIGTERM];

/// The flags to set on a stop signal, once [`route_stop_signals`] ran.
static ROUTED: OnceLock<Mutex<Vec<Arc<AtomicBool>>>> = OnceLock::new();

/// `signals` as a signal set.
fn signal_set(signals: &[libc::c_int]) -> libc::sigset_t {
    // SAFETY: sigemptyset and sigaddset only write the set they are given, a local one.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for s in signals {
            libc::sigaddset(&mut set, *s);
        }
        set
    }
}

/// Blocks SIGINT and SIGTERM in the calling thread (and so in every thread
/// it starts from now on) and takes them in a thread of their own. Call it
/// first in `main`, before any thread exists; calling it again does nothing.
pub fn route_stop_signals() -> Result<(), RosError> {
    if ROUTED.get().is_some() {
        return Ok(());
    }
    let set = signal_set(&STOP_SIGNALS);
    // SAFETY: pthread_sigmask changes only the calling thread's mask; `set` is a valid set.
    let rc = unsafe { libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) };
    if rc != 0 {
        return Err(RosError::Executor(format!("blocking the stop signals: {}", std::io::Error::from_raw_os_error(rc))));
    }
    ROUTED.get_or_init(|| Mutex::new(Vec::new()));
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || loop {
            let mut sig: libc::c_int = 0;
            // SAFETY: sigwait reads `set` and writes `sig`, both valid for the call.
            if unsafe { libc::sigwait(&set, &mut sig) } != 0 {
                continue;
            }
            let flags = ROUTED.get().map(|m| m.lock().unwrap_or_else(|p| p.into_inner()).clone()).unwrap_or_default();
            if flags.is_empty() {
                end_as_by_default(sig);
            }
            for f in flags {
                f.store(true, Ordering::SeqCst);
            }
        })
        .map_err(|e| RosError::Executor(format!("starting the signal thread: {e}")))?;
    Ok(())
}

/// Ends the process by `sig`'s default action, as if nobody had taken it.
fn end_as_by_default(sig: libc::c_int) -> ! {
    let one = signal_set(&[sig]);
    // SAFETY: resets `sig` to its default action, unblocks it in this thread
    // and sends it to this thread, which then ends the process; the exit
    // after it is only reached if the default action did not end it.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        libc::pthread_sigmask(libc::SIG_UNBLOCK, &one, std::ptr::null_mut());
        libc::raise(sig);
    }
    std::process::exit(128 + sig)
}

/// Sets `flag` when SIGINT or SIGTERM arrives: from the signal thread when
/// the process routed them ([`route_stop_signals`]), else from a handler
/// that does nothing else.
pub fn stop_on_signals(flag: &Arc<AtomicBool>) -> Result<(), RosError> {
    if let Some(flags) = ROUTED.get() {
        flags.lock().unwrap_or_else(|p| p.into_inner()).push(Arc::clone(flag));
        return Ok(());
    }
    for sig in STOP_SIGNALS {
        signal_hook::flag::register(sig, Arc::clone(flag))
            .map_err(|e| RosError::Executor(format!("installing the signal handler: {e}")))?;
    }
    Ok(())
}

/// Whether the calling thread blocks every stop signal.
#[cfg(test)]
fn stop_signals_blocked_here() -> bool {
    // SAFETY: pthread_sigmask with a null new set only reads the calling thread's mask into `now`.
    unsafe {
        let mut now: libc::sigset_t = std::mem::zeroed();
        libc::pthread_sigmask(libc::SIG_BLOCK, std::ptr::null(), &mut now);
        STOP_SIGNALS.iter().all(|s| libc::sigismember(&now, *s) == 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn routed_stop_signals_are_blocked_in_the_threads_started_after() {
        // In a thread of its own, so that the test harness's threads keep their masks
        // (what a signal does to a routed process: tests/bags.rs, tests/graph.rs).
        std::thread::spawn(|| {
            route_stop_signals().unwrap();
            route_stop_signals().unwrap();
            assert!(stop_signals_blocked_here());
            assert!(std::thread::spawn(stop_signals_blocked_here).join().unwrap(), "a thread started after inherits the mask");
            let flag = Arc::new(AtomicBool::new(false));
            stop_on_signals(&flag).unwrap();
            assert_eq!(ROUTED.get().unwrap().lock().unwrap().len(), 1, "the flag waits on the signal thread, no handler");
        })
        .join()
        .unwrap();
    }
}
