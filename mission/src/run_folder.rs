//! The run folder a mission writes (`runs/<name>-<seed>/`): its name, made safe from the
//! mission file's free-text name, and its files, each written under a temporary name in the
//! same folder and renamed into place, so a crash, a full disk or a second run never leaves
//! a half-written `report.json` or plot for a reader to take as whole.

use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Longest folder-name part taken from a mission name; the rest is cut.
pub const MAX_NAME_CHARS: usize = 100;

/// The run folder's name for a mission name and seed: `<name>-<seed>`, where every
/// character of the name outside `[A-Za-z0-9._-]` becomes `_`, no `..` survives, the name
/// does not start with `.` (no hidden or parent folder), and an empty name is `mission`.
/// The result is one path component: joining it cannot leave the folder it is joined to.
pub fn run_folder_name(mission_name: &str, seed: u64) -> String {
    let mut name: String = mission_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .take(MAX_NAME_CHARS)
        .collect();
    while name.contains("..") {
        name = name.replace("..", "_");
    }
    if let Some(rest) = name.strip_prefix('.') {
        name = format!("_{rest}");
    }
    if name.is_empty() {
        name = "mission".into();
    }
    format!("{name}-{seed}")
}

/// The default run folder, `runs/<run_folder_name>`.
pub fn default_run_folder(mission_name: &str, seed: u64) -> PathBuf {
    Path::new("runs").join(run_folder_name(mission_name, seed))
}

/// The temporary name `path`'s contents are written under: a hidden sibling in the same
/// folder (so the rename cannot cross file systems) that keeps the extension, because
/// plot writers pick the image format from it.
pub fn temporary_sibling(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = match path.extension() {
        Some(ext) => format!(
            ".{stem}.tmp-{}.{}",
            std::process::id(),
            ext.to_string_lossy()
        ),
        None => format!(".{stem}.tmp-{}", std::process::id()),
    };
    path.with_file_name(tmp)
}

/// Writes `contents` to `path` atomically: a temporary sibling, synced, then renamed over
/// `path`. On failure `path` is untouched and the temporary file is removed.
pub fn write_atomically(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    replace_atomically(path, |tmp| -> std::io::Result<()> {
        let mut f = std::fs::File::create(tmp)?;
        f.write_all(contents)?;
        f.sync_all()
    })
}

/// Lets `write` produce `path`'s contents at a temporary sibling (handed to it), then
/// renames that over `path`. When `write` or the rename fails, `path` is untouched and the
/// temporary file is removed; when `write` succeeds without creating the file (a plot with
/// nothing to draw), `path` is left as it is.
pub fn replace_atomically<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temporary_sibling(path);
    let result = write(&tmp).and_then(|()| {
        if tmp.exists() {
            std::fs::rename(&tmp, path).map_err(E::from)
        } else {
            Ok(())
        }
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordinary_names_are_kept() {
        assert_eq!(run_folder_name("apartment_keys", 1), "apartment_keys-1");
        assert_eq!(run_folder_name("office-v2.1", 7), "office-v2.1-7");
    }

    #[test]
    fn names_cannot_leave_the_runs_folder() {
        for (name, want) in [
            ("../../etc/passwd", "____etc_passwd-3"),
            ("..", "_-3"),
            ("a/b\\c", "a_b_c-3"),
            ("/abs", "_abs-3"),
            (".hidden", "_hidden-3"),
            ("a...b", "a_.b-3"),
            ("", "mission-3"),
            ("keys in the kitchen ü", "keys_in_the_kitchen__-3"),
        ] {
            let got = run_folder_name(name, 3);
            assert_eq!(got, want, "{name:?}");
            assert!(!got.contains(".."), "{got}");
            let p = Path::new("runs").join(&got);
            assert_eq!(p.components().count(), 2, "{got}");
            assert_eq!(p.parent(), Some(Path::new("runs")));
        }
        let long = "x".repeat(1000);
        assert_eq!(run_folder_name(&long, 0).len(), MAX_NAME_CHARS + 2);
        assert_eq!(
            default_run_folder("../x", 5),
            Path::new("runs").join("__x-5")
        );
    }

    #[test]
    fn the_temporary_file_is_a_hidden_sibling_with_the_same_extension() {
        let t = temporary_sibling(Path::new("runs/a-1/beliefs.png"));
        assert_eq!(t.parent(), Some(Path::new("runs/a-1")));
        let name = t.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(".beliefs.tmp-") && name.ends_with(".png"),
            "{name}"
        );
    }

    #[test]
    fn writes_replace_the_file_whole_and_leave_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("report.json");
        std::fs::write(&p, b"old").unwrap();
        write_atomically(&p, b"{\"new\": true}").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"{\"new\": true}");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "only report.json: {names:?}");
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("target.png");
        std::fs::write(&p, b"old plot").unwrap();
        let r = replace_atomically(&p, |tmp| -> std::io::Result<()> {
            std::fs::write(tmp, b"half a plo")?;
            Err(std::io::Error::other("disk full"))
        });
        assert_eq!(r.unwrap_err().to_string(), "disk full");
        assert_eq!(std::fs::read(&p).unwrap(), b"old plot");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_writer_that_writes_nothing_leaves_the_path_alone() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("map.png");
        replace_atomically(&p, |_| -> std::io::Result<()> { Ok(()) }).unwrap();
        assert!(!p.exists());
    }

    #[test]
    fn a_write_into_a_missing_folder_fails_cleanly() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("gone").join("report.json");
        assert!(write_atomically(&p, b"x").is_err());
    }
}
