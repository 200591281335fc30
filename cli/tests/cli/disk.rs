//! Full disks and read-only places: every command's outputs onto a small
//! tmpfs, and onto a read-only one, fail with an error naming the path and
//! the cause, exit ≠ 0, leave no half-written or temporary file, and leave
//! earlier files as they were. The tests mount their own tmpfs (they need
//! root, as in CI) and unmount it after; where mounting is impossible they
//! say so and do nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::{ftrnav, stderr};

/// A tmpfs mounted on a temporary folder, unmounted when dropped.
struct Tmpfs(tempfile::TempDir);

impl Tmpfs {
    /// Mounts one with `options` (e.g. `size=8k`, `ro`), or `None` (with
    /// a message) where this process may not mount.
    #[allow(clippy::print_stderr)] // the test's own note, in the test output
    fn mount(options: &str) -> Option<Tmpfs> {
        let dir = tempfile::tempdir().unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "tmpfs"])
            .arg(dir.path())
            .output()
            .is_ok_and(|o| o.status.success());
        if !mounted {
            eprintln!("skipped: cannot mount a tmpfs here (needs root); the disk tests did not run");
        }
        mounted.then_some(Tmpfs(dir))
    }

    fn path(&self) -> &Path {
        self.0.path()
    }

    /// The names in it, sorted.
    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(self.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
        v.sort();
        v
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.0.path()).status();
    }
}

/// Every writing command, with its outputs in `out` and a dataset in
/// `data` for `pretrain`.
fn writers(out: &Path, data: &Path) -> Vec<Vec<String>> {
    let o = |name: &str| out.join(name).to_string_lossy().into_owned();
    let data = data.to_string_lossy().into_owned();
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        v(&["collect", "--out", &o("d.mcap"), "--episodes", "200"]),
        v(&["evaluate", "--suite", "home", "--controllers", "fl", "--no-plots", "--json", &o("r.json")]),
        v(&["evaluate", "--suite", "home", "--controllers", "fl", "--no-plots", "--record", &o("log.mcap")]),
        v(&["evaluate", "--suite", "home", "--controllers", "fl", "--plots", &o("figs")]),
        v(&["run", "--map", "maps/home.toml", "--record", &o("run.mcap")]),
        v(&["pretrain", "--data", &data, "--out", &o("model"), "--epochs", "1", "--success-pairs", "0"]),
    ]
}

/// A small dataset for `pretrain`, outside the tmpfs.
fn dataset(dir: &Path) -> PathBuf {
    let data = dir.join("d.mcap");
    let o = ftrnav(&["collect", "--out", data.to_str().unwrap(), "--episodes", "20"]);
    assert!(o.status.success(), "{}", stderr(&o));
    data
}

/// Runs `args` and checks that it fails naming a path in `fs` and
/// `cause`, without a panic or a temporary file's name.
fn fails_naming(fs: &Tmpfs, args: &[String], cause: &str) {
    let o = ftrnav(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded ({cause} expected)");
    assert!(err.contains(&fs.path().to_string_lossy().into_owned()), "{args:?}: the path is named: {err}");
    assert!(err.contains(cause), "{args:?}: the cause is named: {err}");
    assert!(!err.contains("panicked") && !err.contains(".ftrnav-"), "{args:?}: no panic, no temporary name: {err}");
}

#[test]
fn a_full_disk_fails_cleanly_and_keeps_earlier_files() {
    let Some(fs) = Tmpfs::mount("size=8k") else { return };
    let scratch = tempfile::tempdir().unwrap();
    let data = dataset(scratch.path());
    // Two pages, both taken by these: an earlier output at a path a
    // command will now fail to write, and another file.
    std::fs::write(fs.path().join("keep.txt"), "earlier").unwrap();
    std::fs::write(fs.path().join("d.mcap"), "an older dataset").unwrap();
    for args in writers(fs.path(), &data) {
        fails_naming(&fs, &args, "No space left on device");
        assert_eq!(fs.names(), ["d.mcap", "keep.txt"], "{args:?} left something behind");
        assert_eq!(std::fs::read_to_string(fs.path().join("d.mcap")).unwrap(), "an older dataset", "{args:?}");
        assert_eq!(std::fs::read_to_string(fs.path().join("keep.txt")).unwrap(), "earlier", "{args:?}");
    }
}

#[test]
fn a_read_only_place_fails_cleanly() {
    let Some(fs) = Tmpfs::mount("ro,size=64k") else { return };
    let scratch = tempfile::tempdir().unwrap();
    let data = dataset(scratch.path());
    let mut all = writers(fs.path(), &data);
    let maps = fs.path().join("maps").to_string_lossy().into_owned();
    all.push(["map", "generate", "--kind", "rooms", "--out", &maps].map(String::from).to_vec());
    for args in all {
        fails_naming(&fs, &args, "Read-only file system");
        assert!(fs.names().is_empty(), "{args:?} wrote {:?}", fs.names());
    }
}
