//! Atomic file writes: a temporary file in the same folder, then a rename.

use std::io::Write;
use std::path::Path;

use crate::MapError;

/// Writes `bytes` to `path` through a temporary file in the same folder and
/// a rename, so a failure never leaves a half-written file (and never
/// clobbers an older one). The file gets ordinary `rw-r--r--` permissions
/// (a bare temporary file would be owner-only).
///
/// Every ftrnav output — maps, datasets, models, reports — goes through
/// this.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new().prefix(".ftrnav-").suffix(".tmp").tempfile_in(dir).map_err(bare)?;
    // Through the bare file: the caller names `path`, and the temporary
    // file's name (which tempfile would add to every error) means nothing
    // to a user.
    tmp.as_file_mut().write_all(bytes)?;
    tmp.as_file_mut().flush()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file().set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// The operating system's error without tempfile's "at path" of the
/// temporary file, whose name means nothing to a user (the caller names
/// the file it was writing).
fn bare(e: std::io::Error) -> std::io::Error {
    if e.raw_os_error().is_some() {
        return e;
    }
    let text = e.to_string();
    match text.split_once(" at path ") {
        Some((cause, _)) => std::io::Error::new(e.kind(), cause.to_string()),
        None => e,
    }
}

/// Checks, before minutes of work are spent, that a file can be written at
/// `path`: its folder is created if needed and a temporary file made and
/// removed there. The error says which folder or file failed.
pub fn check_writable(path: &Path) -> Result<(), MapError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    check_writable_dir(dir).map_err(|e| match e {
        MapError::Io { source, .. } => MapError::Io { path: path.to_path_buf(), source },
        e => e,
    })
}

/// [`check_writable`] for a folder that will hold the outputs: a byte is
/// written to a temporary file there, so a full disk is found before the
/// work, not after. Folders it creates are removed again when the check
/// fails, so a failed check leaves nothing behind.
pub fn check_writable_dir(dir: &Path) -> Result<(), MapError> {
    let io = |source| MapError::Io { path: dir.to_path_buf(), source };
    // The folders about to be created, deepest first.
    let created: Vec<&Path> = dir.ancestors().take_while(|p| !p.as_os_str().is_empty() && !p.exists()).collect();
    std::fs::create_dir_all(dir).map_err(io)?;
    let probe = || tempfile::NamedTempFile::new_in(dir)?.as_file_mut().write_all(b"\n");
    probe().map_err(|e| {
        for p in &created {
            let _ = std::fs::remove_dir(p);
        }
        io(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_files_and_leaves_nothing_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        // A folder in the way: the rename fails, the temporary file is gone.
        let blocked = dir.path().join("sub");
        std::fs::create_dir(&blocked).unwrap();
        assert!(write_atomic(&blocked, b"x").is_err());
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 2, "{names:?}");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(std::fs::metadata(&p).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }
}
