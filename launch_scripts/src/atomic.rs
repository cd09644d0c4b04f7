//! Files written whole or not at all: every output a run, a study or a render leaves behind
//! is written through [`write_atomic`], so a crash or a full disk never leaves half a file.

use std::fs::{self, File};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result};

/// Writes `path` atomically: a temporary file in the same directory, fsync, rename. On any
/// error (a full disk, a read-only directory) the temporary file is removed, `path` is left
/// as it was, and the error names `path`. The temporary's name is unique to the process and
/// the call, so writers of the same file (the shards of a grid starting together, each
/// writing its `grid.json`) do not rename one another's temporary away.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    static CALLS: AtomicU64 = AtomicU64::new(0);
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        CALLS.fetch_add(1, Ordering::Relaxed)
    ));
    let written = (|| -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    written.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        anyhow::Error::new(e).context(format!("writing {}", path.display()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_atomic_write_names_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        // The target is a non-empty directory: the temporary is written, the rename fails.
        let target = dir.path().join("summary.json");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), b"x").unwrap();
        let e = write_atomic(&target, b"{}").unwrap_err();
        assert!(
            format!("{e:#}").contains(&format!("writing {}", target.display())),
            "{e:#}"
        );
        let left: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, ["summary.json"], "{left:?}");
        // A directory that does not exist: named too.
        let e = write_atomic(&dir.path().join("no/such/x.json"), b"{}").unwrap_err();
        assert!(format!("{e:#}").contains("no/such/x.json"), "{e:#}");
    }

    /// Shards of a SLURM array start together and each writes the grid's `grid.json`; with
    /// one temporary name per file, one writer's rename took the other's temporary away
    /// ("writing grid.json: No such file or directory").
    #[test]
    fn concurrent_atomic_writes_of_one_file_all_succeed() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("grid.json");
        std::thread::scope(|s| {
            for _ in 0..8 {
                s.spawn(|| {
                    for _ in 0..200 {
                        write_atomic(&target, b"{\"same\": true}").unwrap();
                    }
                });
            }
        });
        assert_eq!(fs::read(&target).unwrap(), b"{\"same\": true}");
        let left: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, ["grid.json"], "{left:?}");
    }
}
