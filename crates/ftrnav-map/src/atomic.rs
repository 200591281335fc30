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
/// this (or [`write_atomic_set`]). Temporary names start with `.ftrnav-`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    stage(path, bytes)?.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// Writes files that belong together, such as a model's weights and the
/// `model.json` that names their digest: `files` in order, the last one
/// the file a reader opens first. All are written to temporary files
/// before any is renamed, so a failure (a full disk) changes nothing; then
/// the last one's older version is removed and each is renamed into place
/// in order. A process killed at any instant so leaves the older set, the
/// newer set, or the others without the last one — never the last one
/// beside other versions of the others. The error names the file that
/// failed.
pub fn write_atomic_set<'a>(files: &[(&'a Path, &[u8])]) -> Result<(), (&'a Path, std::io::Error)> {
    let staged = files
        .iter()
        .map(|&(path, bytes)| stage(path, bytes).map(|t| (path, t)).map_err(|e| (path, e)))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(&(last, _)) = files.last() {
        match std::fs::remove_file(last) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err((last, e)),
            _ => {}
        }
    }
    for (path, tmp) in staged {
        tmp.persist(path).map_err(|e| (path, e.error))?;
    }
    Ok(())
}

/// `bytes` in a temporary file beside `path`, ready to be renamed there.
fn stage(path: &Path, bytes: &[u8]) -> std::io::Result<tempfile::NamedTempFile> {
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
    Ok(tmp)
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
    // Named like every temporary file of ftrnav's, so one left by a kill
    // is recognisably ours; its name is kept out of the error.
    let probe =
        || tempfile::Builder::new().prefix(".ftrnav-").tempfile_in(dir).map_err(bare)?.as_file_mut().write_all(b"\n");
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

    #[test]
    fn a_set_replaces_every_file_or_none() {
        let dir = tempfile::tempdir().unwrap();
        let (data, index) = (dir.path().join("data.bin"), dir.path().join("index.json"));
        write_atomic_set(&[(&data, b"old data"), (&index, b"old index")]).unwrap();
        write_atomic_set(&[(&data, b"new data"), (&index, b"new index")]).unwrap();
        assert_eq!(std::fs::read(&data).unwrap(), b"new data");
        assert_eq!(std::fs::read(&index).unwrap(), b"new index");
        // A file that cannot be staged (its folder is missing): the error
        // names it, and neither file changes.
        let lost = dir.path().join("missing").join("index.json");
        let (path, _) = write_atomic_set(&[(&data, b"newer"), (&lost, b"newer")]).unwrap_err();
        assert_eq!(path, lost);
        assert_eq!(std::fs::read(&data).unwrap(), b"new data");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 2, "no temporary file left: {names:?}");
        // A rename that fails once all is staged (a folder where the first
        // file goes): the last file's older version is gone first, so it
        // never sits beside a newer version of the others.
        std::fs::remove_file(&data).unwrap();
        std::fs::create_dir(&data).unwrap();
        assert!(write_atomic_set(&[(&data, b"newer"), (&index, b"newer")]).is_err());
        assert!(!index.exists());
    }
}
