//! One attempt of one case: the driver started in its work directory as the leader of a new
//! process group (so that a timeout or a stop kills the driver and whatever it started), with
//! stdout and stderr to files there, and a parent-death signal so that a killed softsweep does
//! not leave it running (Linux; elsewhere on Unix a SIGKILLed softsweep leaves its drivers to
//! finish; off Unix only the driver itself is killed, not what it started).
//!
//! Every attempt also carries a token in its environment ([`TOKEN_VAR`]), which every process
//! it starts inherits, whatever process group or session it moves to. When an attempt ends
//! (exit, timeout, stop), every process still carrying the token is killed: a solver started
//! with `setsid`, `nohup ... &` or a double fork does not outlive its attempt. The token is also
//! written into the work directory's marker, so that after a SIGKILL of softsweep itself (whose
//! drivers die with it, their solvers not necessarily) the resumed case first kills the
//! orphans of the old attempt before it reuses the folder ([`stop_token`]). Processes are found
//! by their environment in /proc (Linux; elsewhere only the process group is killed).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long a process group has between SIGTERM and SIGKILL.
pub const KILL_GRACE: Duration = Duration::from_secs(2);

/// The environment variable holding an attempt's token.
pub const TOKEN_VAR: &str = "SOFTSWEEP_ATTEMPT_ID";

/// File descriptors one running case needs at most at once (stdout and stderr files, the
/// spawn's status pipe, a file read or written), with room to spare.
const FDS_PER_JOB: u64 = 8;
/// File descriptors the rest of the run may hold (chunk files, the output lock, threads).
const FDS_BASE: u64 = 64;

/// A number unlikely to repeat (time and a counter), for tokens.
pub fn nonce() -> u64 {
    static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0);
    t ^ (N.fetch_add(1, std::sync::atomic::Ordering::Relaxed) << 48)
}

/// The processes (other than this one) whose environment holds `TOKEN_VAR=token`.
#[cfg(target_os = "linux")]
pub fn with_token(token: &str) -> Vec<u32> {
    let entry = format!("{TOKEN_VAR}={token}");
    let me = std::process::id();
    let Ok(rd) = std::fs::read_dir("/proc") else { return vec![] };
    rd.filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()))
        .filter(|&pid| pid != me)
        .filter(|pid| std::fs::read(format!("/proc/{pid}/environ")).is_ok_and(|env| env.split(|&b| b == 0).any(|v| v == entry.as_bytes())))
        .collect()
}
#[cfg(not(target_os = "linux"))]
pub fn with_token(_token: &str) -> Vec<u32> {
    vec![]
}

/// Kill every process carrying the token (those a driver started and that left its process
/// group) and wait until none is left; Err naming them if some outlive [`KILL_GRACE`].
pub fn stop_token(token: &str) -> Result<(), String> {
    if token.is_empty() {
        return Ok(());
    }
    let t = Instant::now();
    loop {
        let pids = with_token(token);
        if pids.is_empty() {
            return Ok(());
        }
        if t.elapsed() > KILL_GRACE {
            return Err(format!(
                "process{} {} of an earlier attempt of this case still run{} there and could not be killed; the folder is not reused while {} run{}",
                if pids.len() > 1 { "es" } else { "" },
                pids.iter().map(u32::to_string).collect::<Vec<_>>().join(", "),
                if pids.len() > 1 { "" } else { "s" },
                if pids.len() > 1 { "they" } else { "it" },
                if pids.len() > 1 { "" } else { "s" },
            ));
        }
        #[cfg(unix)]
        for pid in pids {
            // SAFETY: kill(2) of a process found by its environment; no memory effects.
            unsafe {
                libc::kill(pid as libc::pid_t, libc::SIGKILL);
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Make sure `jobs` cases can run at once without running out of file descriptors: raise the
/// soft RLIMIT_NOFILE towards the hard one where needed, else say what to change.
pub fn reserve_descriptors(jobs: usize) -> Result<(), String> {
    let need = FDS_BASE + FDS_PER_JOB * jobs as u64;
    #[cfg(unix)]
    {
        let mut lim = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
        // SAFETY: getrlimit(2) writes the struct it is given.
        if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) } != 0 {
            return Ok(());
        }
        // rlim_t is u64 on Linux, other widths elsewhere.
        #[allow(clippy::unnecessary_cast)]
        let (cur, max) = (lim.rlim_cur as u64, lim.rlim_max as u64);
        if cur >= need || lim.rlim_cur == libc::RLIM_INFINITY {
            return Ok(());
        }
        if max >= need || lim.rlim_max == libc::RLIM_INFINITY {
            let raised = libc::rlimit { rlim_cur: need as libc::rlim_t, rlim_max: lim.rlim_max };
            // SAFETY: setrlimit(2) reads the struct it is given.
            if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &raised) } == 0 {
                return Ok(());
            }
        }
        return Err(format!(
            "command.jobs = {jobs} needs about {need} file descriptors at once, and this process may open {cur} (ulimit -n; hard limit {max}): lower command.jobs to {} or raise the limit",
            (cur.saturating_sub(FDS_BASE) / FDS_PER_JOB).max(1)
        ));
    }
    #[allow(unreachable_code)]
    {
        let _ = need;
        Ok(())
    }
}

/// Whether an I/O error is the machine running out of file descriptors or processes.
fn out_of_resources(e: &std::io::Error) -> bool {
    #[cfg(unix)]
    {
        matches!(e.raw_os_error(), Some(libc::EMFILE | libc::ENFILE | libc::EAGAIN | libc::ENOMEM))
    }
    #[cfg(not(unix))]
    {
        let _ = e;
        false
    }
}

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
    /// The machine is out of file descriptors or processes: the run's problem, not the case's.
    Resources(String),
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
///
/// When the attempt ends, however it ends, every process still carrying `token` (see the
/// module's text) is killed.
pub fn run(argv: &[String], dir: &Path, env: &[(String, String)], token: &str, timeout: Option<f64>, stop: &dyn Fn() -> bool) -> Exit {
    let exit = run_group(argv, dir, env, timeout, stop);
    if let Err(m) = stop_token(token) {
        if exit == Exit::Success {
            return Exit::Failed(m);
        }
    }
    exit
}

fn run_group(argv: &[String], dir: &Path, env: &[(String, String)], timeout: Option<f64>, stop: &dyn Fn() -> bool) -> Exit {
    let open = |name: &str| std::fs::File::create(dir.join(name));
    let (out, err) = match (open("stdout.txt"), open("stderr.txt")) {
        (Ok(o), Ok(e)) => (o, e),
        (Err(e), _) | (_, Err(e)) if out_of_resources(&e) => return Exit::Resources(format!("cannot create stdout.txt/stderr.txt in {}: {e}", dir.display())),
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
        Err(e) if out_of_resources(&e) => return Exit::Resources(format!("cannot start `{}`: {e}", argv[0])),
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

/// The last `n` non-empty lines of a file (for a failure's message), joined with ` | `: only
/// its last 16 KiB are read, however large the file.
pub fn tail(path: &Path, n: usize) -> String {
    use std::io::{Read, Seek, SeekFrom};
    const TAIL: u64 = 16_384;
    let Ok(mut f) = std::fs::File::open(path) else { return String::new() };
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    if f.seek(SeekFrom::Start(len.saturating_sub(TAIL))).is_err() {
        return String::new();
    }
    let mut bytes = Vec::with_capacity(TAIL as usize);
    if f.take(TAIL).read_to_end(&mut bytes).is_err() {
        return String::new();
    }
    let text = String::from_utf8_lossy(&bytes);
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
        let token = format!("test-{}", nonce());
        let env = [("SOFTSWEEP_CASE".to_string(), "3".to_string()), (TOKEN_VAR.to_string(), token.clone())];
        (run(&argv, &dir, &env, &token, timeout, &|| false), dir)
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
    fn the_tail_of_a_huge_stderr_is_read_without_reading_the_file() {
        // A 64 GiB sparse file ending in two lines: reading it whole would abort on memory.
        let dir = std::env::temp_dir().join(format!("softsweep-tail-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("stderr.txt");
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(64 << 30).unwrap();
        drop(f);
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(b"\nsolver: increment 7 diverged\nexit\n").unwrap();
        drop(f);
        assert_eq!(tail(&p, 2), "solver: increment 7 diverged | exit");
        std::fs::remove_dir_all(&dir).unwrap();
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
