//! Atomic file publication: write to a temporary file in the same folder, flush, fsync,
//! rename over the target, fsync the folder.

use crate::error::Error;
use std::io::Write;
use std::path::Path;

/// What marks a temporary file of [`write_atomic`]: `.<name>.softsweep-tmp-<pid>`. Only files
/// with this mark are ever removed as leftovers of a killed writer.
pub const TEMP_MARK: &str = ".softsweep-tmp-";

/// Whether a file name is one of [`write_atomic`]'s temporaries.
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(TEMP_MARK)
}

/// Write `value` as pretty JSON with a final newline, atomically.
pub fn write_json_atomic<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), Error> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// Write `path` atomically with the bytes produced by `fill`.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), Error> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}{TEMP_MARK}{}", std::process::id()));
    let oe = |source| Error::Output { path: path.to_path_buf(), source };
    let res = (|| -> std::io::Result<()> {
        let f = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(f);
        fill(&mut w)?;
        w.flush()?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.map_err(oe)
}

/// An exclusive hold on an output folder for the life of a run (`flock(2)` on the folder
/// itself, so no lock file is left behind; released when the process ends, however it ends).
/// A second softsweep run, merge or shard into the same folder is refused while one holds it:
/// two writers would retire each other's temporaries, chunks and work directories.
#[derive(Debug)]
pub struct FolderLock {
    _dir: std::fs::File,
}

impl FolderLock {
    /// Take the folder `dir` (which exists), or say that another run holds it.
    pub fn acquire(dir: &Path) -> Result<FolderLock, Error> {
        let f = std::fs::File::open(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })?;
        #[cfg(unix)]
        {
            use std::os::unix::io::AsRawFd;
            // SAFETY: flock(2) on a descriptor this function owns; no memory effects.
            let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
            if r != 0 {
                let e = std::io::Error::last_os_error();
                if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
                    return Err(Error::Refused {
                        path: dir.to_path_buf(),
                        message: "another softsweep run is writing into this folder (it holds the folder's lock); wait for it to end, or use another --out".into(),
                    });
                }
                // A file system without flock (some network mounts): run unlocked.
            }
        }
        Ok(FolderLock { _dir: f })
    }
}
