//! Output paths checked before any work starts, so a long run is never lost to a typo: a folder
//! must not be a file, a file must not be a folder, and the nearest existing folder above either
//! must be a folder this process can write into (missing folders are created later, like
//! `mkdir -p`).

use std::path::{Path, PathBuf};

use crate::plan::InputError;

/// Every output of a `run`: `--out`, the pictures and their folders.
pub fn check_run(plan: &crate::plan::RunPlan) -> Result<(), InputError> {
    let p = &plan.pictures;
    if let Some(out) = &plan.out {
        check("--out", out, Kind::Folder)?;
    }
    for (flag, file) in [("--snapshot", &p.snapshot), ("--surface", &p.surface)] {
        if let Some(file) = file {
            check(flag, file, Kind::File)?;
        }
    }
    if let Some((file, _)) = &p.gif {
        check("--gif", file, Kind::File)?;
    }
    if let Some((_, dir)) = &p.snapshot_every {
        check("--snapshot-every", dir, Kind::Folder)?;
    }
    if let Some(dir) = &p.charts {
        check("--charts", dir, Kind::Folder)?;
    }
    Ok(())
}

/// What an output path must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A folder the command writes files into.
    Folder,
    /// A single file.
    File,
}

/// Checks that `path`, given by `flag`, can be written as a `kind`; nothing is created.
pub fn check(flag: &str, path: &Path, kind: Kind) -> Result<(), InputError> {
    let shown = path.display();
    match (std::fs::metadata(path), kind) {
        (Ok(m), Kind::Folder) if !m.is_dir() => {
            return Err(InputError(format!("{flag} {shown}: exists and is not a folder")));
        }
        (Ok(m), Kind::File) if m.is_dir() => {
            return Err(InputError(format!("{flag} {shown}: is a folder, expected a file name")));
        }
        (Ok(_), Kind::Folder) => return writable(flag, path, path),
        _ => {}
    }
    let folder = nearest_existing(path);
    match std::fs::metadata(&folder) {
        Ok(m) if m.is_dir() => writable(flag, path, &folder),
        Ok(_) => Err(InputError(format!("{flag} {shown}: {} is a file, not a folder", folder.display()))),
        Err(e) => Err(InputError(format!("{flag} {shown}: cannot read {}: {e}", folder.display()))),
    }
}

/// The path itself or its closest ancestor that exists (the current folder for a bare name).
fn nearest_existing(path: &Path) -> PathBuf {
    let mut here = path;
    loop {
        match here.parent() {
            Some(p) if p.as_os_str().is_empty() => return PathBuf::from("."),
            Some(p) if std::fs::symlink_metadata(p).is_ok() => return p.to_path_buf(),
            Some(p) => here = p,
            None => return here.to_path_buf(),
        }
    }
}

/// Writability, asked of the file system itself (permission bits say nothing for root, nor for
/// a read-only mount): a probe file is created in `folder` and removed at once.
fn writable(flag: &str, path: &Path, folder: &Path) -> Result<(), InputError> {
    let probe = folder.join(format!(".altruist-write-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(file) => {
            drop(file);
            // A probe left behind is harmless; failing the run for it would not be.
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(InputError(format!("{flag} {}: cannot write into {}: {e}", path.display(), folder.display()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_folders_and_missing_parents() {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("afile");
        std::fs::write(&file, "x").expect("write");
        assert!(check("--out", &file, Kind::Folder).is_err_and(|e| e.0.ends_with("exists and is not a folder")));
        assert!(
            check("--out", &file.join("sub"), Kind::Folder).is_err_and(|e| e.0.contains("is a file, not a folder"))
        );
        assert!(check("--gif", dir.path(), Kind::File).is_err_and(|e| e.0.contains("is a folder")));
        assert!(check("--out", &dir.path().join("a/b/c"), Kind::Folder).is_ok());
        assert!(check("--gif", &dir.path().join("a/run.gif"), Kind::File).is_ok());
        assert!(check("--gif", &file, Kind::File).is_ok(), "an existing file is replaced");
        assert_eq!(std::fs::read_dir(dir.path()).expect("list").count(), 1, "no probe left, nothing created");
    }
}
