//! Error types. Library code returns these; only `main` prints and exits.

use std::path::PathBuf;

/// A problem with a scene file, located by line/column or by key path.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the scene: {source}")]
    Io {
        /// File.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// File.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{file}: `{key}`: {message}")]
    Invalid {
        /// File.
        file: String,
        /// Dotted key path of the offending value.
        key: String,
        /// What was expected.
        message: String,
    },
}

/// Top-level error of a softsweep command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Scene problem.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A command-line override (`--set key=value`, `--method`, `--case`) is malformed.
    #[error("{arg}: {message}")]
    Override {
        /// The argument as given.
        arg: String,
        /// What was expected.
        message: String,
    },
    /// Writing an output failed.
    #[error("{}: cannot write: {source}", path.display())]
    Output {
        /// Path.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A requested feature or backend is not available.
    #[error("{0}")]
    Unsupported(String),
    /// A run refuses to go on because of what it found in its folder: a file or folder it did
    /// not write in the way, a symbolic link leading out of it, another run writing there, or
    /// a resource of the machine (file descriptors) too small for the run.
    #[error("{}: {message}", path.display())]
    Refused {
        /// The path in question.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A chunk file of a streamed run is unreadable, incomplete or of another run.
    #[error("{}: {message}", path.display())]
    Chunk {
        /// Path.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// `softsweep merge`: the parts do not form one complete run.
    #[error("merge: {0}")]
    Merge(String),
    /// A data file of `softsweep fit` is malformed (missing columns, non-numeric cells, too
    /// few points, constant data).
    #[error("{file}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Data {
        /// File.
        file: String,
        /// 1-based line, where one is to blame.
        line: Option<usize>,
        /// What was expected.
        message: String,
    },
    /// A case failed under `on_failure = "abort"`.
    #[error("case {case} failed ({status}): {message}; stopped (on_failure = abort; finished chunks are kept for --resume)")]
    CaseFailed {
        /// Flat case index.
        case: usize,
        /// Status.
        status: String,
        /// Why.
        message: String,
    },
    /// The run was stopped by a signal (Ctrl-C, SIGTERM) before every case finished.
    #[error("interrupted: {done} of {planned} cases finished and kept in {}; running cases were stopped and count as not done. Continue with the same command and --resume", dir.display())]
    Interrupted {
        /// The run's folder.
        dir: PathBuf,
        /// Cases finished (resumed ones included).
        done: usize,
        /// Cases of the run (or shard).
        planned: usize,
    },
}

impl Error {
    /// The process exit status for this error: 130 (as a shell reports SIGINT) for an
    /// interrupted run, 2 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Interrupted { .. } => 130,
            _ => 2,
        }
    }
}
