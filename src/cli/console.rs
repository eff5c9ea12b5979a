//! The commands' console output.

/// `println!` for the commands' results: a closed standard output (`softsweep run | head -1`)
/// stops the printing, never the command (Rust's `println!` panics on EPIPE, exit 101); the
/// files a run writes do not depend on who reads its console.
macro_rules! say {
    ($($t:tt)*) => {
        $crate::cli::console::say_line(format_args!($($t)*))
    };
}

/// Whether standard output was found closed.
static STDOUT_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Write one line to standard output unless it is closed (see `say!`).
pub fn say_line(args: std::fmt::Arguments) {
    use std::io::Write;
    if STDOUT_CLOSED.load(std::sync::atomic::Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if out.write_fmt(args).and_then(|_| out.write_all(b"\n")).and_then(|_| out.flush()).is_err() {
        // A closed pipe or a full disk behind a redirect: nothing more is printed.
        STDOUT_CLOSED.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}
