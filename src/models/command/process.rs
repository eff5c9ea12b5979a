//! One attempt of one case: the driver started in its work directory as the leader of a new
//! process group (so that a timeout or a stop kills the driver and whatever it started), with
//! stdout and stderr to files there, and a parent-death signal so that a killed softsweep does
//! not leave it running (Linux; elsewhere on Unix a SIGKILLed softsweep leaves its drivers to
//! finish; off Unix only the driver itself is killed, not what it started).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long a process group has between SIGTERM and SIGKILL.
pub const KILL_GRACE: Duration = Duration::from_secs(2);

/// How an attempt ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Exit {
    /// Exit status 0.
    Success,
    /// A non-zero exit status or a signal: what to say.
    Failed(String),
    /// Killed at the time limit.
    Timeout(f64),
    /// Killed because the run is stopping.
    Stopped,
    /// The program could not be started.
    NotStarted(String),
}

/// Send `sig` to the process group `pgid` (ignoring a group that is gone).
#[cfg(unix)]
fn signal_group(pgid: u32, sig: libc::c_int) {
    // SAFETY: kill(2) with a negative pid signals a process group; it has no memory effects.
    unsafe {
        libc::kill(-(pgid as libc::pid_t), sig);
    }
}

/// Make the driver the leader of a new process group, killed with softsweep (Linux).
#[cfg(unix)]
fn configure(cmd: &mut Command) {
    use std::os::unix::process::CommandExt;
    cmd.process_group(0);
    #[cfg(target_os = "linux")]
    // SAFETY: the closure runs in the child between fork and exec and calls only prctl(2),
    // which is async-signal-safe; it allocates nothing.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong, 0, 0, 0);
            Ok(())
        });
    }
}
#[cfg(not(unix))]
fn configure(_cmd: &mut Command) {}

/// Stop a process group: SIGTERM, up to [`KILL_GRACE`] for the leader to exit, then SIGKILL to
/// whatever is left of the group; the leader is reaped.
#[cfg(unix)]
fn kill_group(child: &mut std::process::Child) {
    let pgid = child.id();
    signal_group(pgid, libc::SIGTERM);
    let t = Instant::now();
    while t.elapsed() < KILL_GRACE {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    signal_group(pgid, libc::SIGKILL);
    let _ = child.wait();
}
#[cfg(not(unix))]
fn kill_group(child: &mut std::process::Child) {
    let _ = child.kill();
    let _ = child.wait();
}

/// After the leader exited: kill what it left in its group.
fn clear_group(_child: &std::process::Child) {
    #[cfg(unix)]
    signal_group(_child.id(), libc::SIGKILL);
}

/// How a finished driver ended.
fn exit_of(status: std::process::ExitStatus) -> Exit {
    #[cfg(unix)]
    let signal = std::os::unix::process::ExitStatusExt::signal(&status);
    #[cfg(not(unix))]
    let signal: Option<i32> = None;
    match (status.code(), signal) {
        (Some(0), _) => Exit::Success,
        (Some(c), _) => Exit::Failed(format!("exit code {c}")),
        (None, Some(s)) => Exit::Failed(format!("killed by signal {s}")),
        (None, None) => Exit::Failed("ended without an exit code".into()),
    }
}

/// Run `argv` in `dir` with `env` added to softsweep's environment, stdout and stderr to
/// `stdout.txt` and `stderr.txt` there, for at most `timeout` seconds; `stop()` is polled and
/// kills the attempt when it says so.
pub fn run(argv: &[String], dir: &Path, env: &[(String, String)], timeout: Option<f64>, stop: &dyn Fn() -> bool) -> Exit {
    let open = |name: &str| std::fs::File::create(dir.join(name));
    let (out, err) = match (open("stdout.txt"), open("stderr.txt")) {
        (Ok(o), Ok(e)) => (o, e),
        (Err(e), _) | (_, Err(e)) => return Exit::NotStarted(format!("cannot create stdout.txt/stderr.txt in {}: {e}", dir.display())),
    };
    let mut cmd = Command::new(&argv[0]);
    cmd.args(&argv[1..]).current_dir(dir).stdin(Stdio::null()).stdout(out).stderr(err);
    for (k, v) in env {
        cmd.env(k, v);
    }
    configure(&mut cmd);
    let t0 = Instant::now();
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => return Exit::NotStarted(format!("cannot start `{}`: {e}", argv[0])),
    };
    let mut poll = Duration::from_millis(1);
    loop {
        match child.try_wait() {
            Ok(Some(status)) => {
                // The leader is gone; anything it left in its group goes too.
                clear_group(&child);
                return exit_of(status);
            }
            Ok(None) => {}
            Err(e) => {
                kill_group(&mut child);
                return Exit::Failed(format!("cannot wait for the driver: {e}"));
            }
        }
        if stop() {
            kill_group(&mut child);
            return Exit::Stopped;
        }
        if let Some(limit) = timeout {
            if t0.elapsed().as_secs_f64() >= limit {
                kill_group(&mut child);
                return Exit::Timeout(limit);
            }
        }
        std::thread::sleep(poll);
        poll = (poll * 2).min(Duration::from_millis(25));
    }
}

/// The last `n` non-empty lines of a file (for a failure's message), joined with ` | `.
pub fn tail(path: &Path, n: usize) -> String {
    let Ok(bytes) = std::fs::read(path) else { return String::new() };
    let from = bytes.len().saturating_sub(16_384);
    let text = String::from_utf8_lossy(&bytes[from..]);
    let lines: Vec<&str> = text.lines().map(str::trim_end).filter(|l| !l.trim().is_empty()).collect();
    lines[lines.len().saturating_sub(n)..].join(" | ")
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    fn sh(script: &str, timeout: Option<f64>) -> (Exit, std::path::PathBuf) {
        let dir = std::env::temp_dir().join(format!("softsweep-proc-{}-{}", std::process::id(), script.len()));
        std::fs::create_dir_all(&dir).unwrap();
        let argv = vec!["sh".to_string(), "-c".to_string(), script.to_string()];
        (run(&argv, &dir, &[("SOFTSWEEP_CASE".into(), "3".into())], timeout, &|| false), dir)
    }

    #[test]
    fn exit_codes_and_output() {
        let (e, d) = sh("echo out; echo \"case $SOFTSWEEP_CASE\" >&2; exit 0", None);
        assert_eq!(e, Exit::Success);
        assert_eq!(tail(&d.join("stderr.txt"), 3), "case 3");
        let (e, _) = sh("exit 3", None);
        assert_eq!(e, Exit::Failed("exit code 3".into()));
        let (e, _) = sh("kill -9 $$", None);
        assert_eq!(e, Exit::Failed("killed by signal 9".into()));
    }

    #[test]
    fn a_hang_is_killed_with_its_group() {
        // The driver starts a grandchild in its group; the timeout kills both.
        let t = Instant::now();
        let (e, d) = sh("sleep 30 & echo $! > grandchild; sleep 30", Some(0.3));
        assert_eq!(e, Exit::Timeout(0.3));
        assert!(t.elapsed() < Duration::from_secs(10));
        let pid: i32 = std::fs::read_to_string(d.join("grandchild")).unwrap().trim().parse().unwrap();
        std::thread::sleep(Duration::from_millis(100));
        // SAFETY: signal 0 only checks that the process exists.
        let alive = unsafe { libc::kill(pid, 0) } == 0 && !std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default().contains(") Z");
        assert!(!alive, "the grandchild survived the timeout");
    }
}
