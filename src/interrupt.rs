//! Ctrl-C (SIGINT), SIGTERM and SIGHUP for runs that start external programs: the first signal
//! asks the run to stop (no new case starts, running cases are killed and recorded as not
//! done, the finished chunks stay for `--resume`); a second one exits at once.
//!
//! Only a model that runs other programs installs the handler ([`install`]); the built-in models
//! keep the default disposition (the process dies, and the chunks already published are what
//! `--resume` continues from).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();

/// Exit status after a second signal (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: i32 = 130;

/// Install the handler (once per process; later calls return the first result).
pub fn install() -> Result<(), String> {
    INSTALLED
        .get_or_init(|| {
            ctrlc::set_handler(|| {
                if REQUESTED.swap(true, Ordering::SeqCst) {
                    // A second signal: leave now (children started with a parent-death signal die
                    // with us).
                    std::process::exit(EXIT_INTERRUPTED);
                }
            })
            .map_err(|e| format!("cannot install the signal handler: {e}"))
        })
        .clone()
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// Ask for a stop from inside the process (what a signal does; used by tests and by a model
/// that must stop the run).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}
