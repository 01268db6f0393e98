//! The one writer of a user's output files (`--out readings.csv`,
//! `--out-params p.toml`): a file is written only where no file is, never
//! replacing one, and never half-written.
//!
//! [`check_new`] runs before any work: the path must not exist, its folder
//! must, and a file must be creatable there (probed by creating and removing
//! an exclusive temporary file, so `/proc/p.toml` or a read-only folder is
//! refused before the computation, not after it).
//!
//! [`write_new`] writes the bytes to a temporary file in the same folder
//! created with `O_EXCL` (`create_new`), syncs it, then *links* it to the
//! final name: `link(2)` fails if the name exists, so a file that appeared
//! meanwhile (another run, the user) is never replaced — rename without
//! replace, race-free, unlike check-then-rename. The temporary is removed
//! in every case.

use crate::report::ReportError;
use std::io::Write;
use std::path::{Path, PathBuf};

fn refused(path: &Path, reason: String) -> ReportError {
    ReportError::Refused {
        path: path.to_path_buf(),
        reason,
    }
}

/// The folder `path` is written into (`.` for a bare name).
fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A temporary name next to `path`, unique to this process and call.
fn temporary(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let k = NEXT.fetch_add(1, Ordering::SeqCst);
    folder(path).join(format!(".{name}.tmp{}-{k}", std::process::id()))
}

/// Refuse an output file that exists (also a dangling symbolic link), whose
/// folder does not exist, or where no file can be created — before any work.
pub fn check_new(path: &Path) -> Result<(), ReportError> {
    if path.as_os_str().is_empty() {
        return Err(refused(path, "is an empty path".into()));
    }
    if std::fs::symlink_metadata(path).is_ok() {
        return Err(refused(
            path,
            "exists; choose another name (files are never overwritten)".into(),
        ));
    }
    let dir = folder(path);
    if !dir.is_dir() {
        return Err(refused(
            path,
            format!("folder {} does not exist", dir.display()),
        ));
    }
    let probe = temporary(path);
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(refused(
            path,
            format!("cannot create a file in {}: {e}", dir.display()),
        )),
    }
}

/// Write `bytes` to the new file `path`: an exclusive temporary file in the
/// same folder, synced, then linked to `path` (fails, replacing nothing, if
/// `path` exists by then). See the module docs.
pub fn write_new(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    check_new(path)?;
    let tmp = temporary(path);
    let io = |p: &Path, source| ReportError::Io {
        path: p.to_path_buf(),
        source,
    };
    let written = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(path, e));
    }
    let linked = std::fs::hard_link(&tmp, path);
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(refused(
            path,
            "appeared while the work ran; not overwritten".into(),
        )),
        Err(e) => Err(io(path, e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("stewart-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn writes_a_new_file_and_never_replaces_one() {
        let d = dir("new");
        let p = d.join("a.csv");
        write_new(&p, b"one").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"one");
        let e = write_new(&p, b"two").unwrap_err();
        assert!(matches!(e, ReportError::Refused { .. }), "{e}");
        assert_eq!(std::fs::read(&p).unwrap(), b"one");
        // No temporary is left behind.
        let names: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
        assert_eq!(names.len(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn refuses_before_work_what_cannot_be_written() {
        let d = dir("check");
        assert!(check_new(&d.join("nope/a.csv")).is_err());
        assert!(check_new(Path::new("/proc/p.toml")).is_err());
        let link = d.join("dangling");
        std::os::unix::fs::symlink(d.join("missing"), &link).unwrap();
        assert!(check_new(&link).is_err());
        assert!(check_new(&d.join("fine.csv")).is_ok());
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }
}
