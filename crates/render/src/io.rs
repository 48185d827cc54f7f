//! Whole-file writes: a temporary file in the same folder, then a rename, so that a reader never
//! sees half a picture.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::RenderError;

pub(crate) fn io_error(path: &Path, source: std::io::Error) -> RenderError {
    RenderError::Io { path: path.to_path_buf(), source }
}

/// The temporary name beside `path`: `.NAME.PID.tmp`.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "picture".into());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Creates the folder that will hold `path`, if it is missing.
pub(crate) fn ensure_parent(path: &Path) -> Result<(), RenderError> {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => fs::create_dir_all(parent).map_err(|e| io_error(parent, e)),
        _ => Ok(()),
    }
}

/// Writes `bytes` to `path` whole.
pub(crate) fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    ensure_parent(path)?;
    let tmp = temp_path(path);
    let result = (|| {
        let mut file = File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io_error(path, e));
    }
    commit(&tmp, path)
}

/// Renames the finished temporary file onto `path`.
pub(crate) fn commit(tmp: &Path, path: &Path) -> Result<(), RenderError> {
    fs::rename(tmp, path).map_err(|e| {
        let _ = fs::remove_file(tmp);
        io_error(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_write_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("altruist-render-io-{}", std::process::id()));
        let path = dir.join("sub").join("a.bin");
        write_whole(&path, b"abc").unwrap();
        write_whole(&path, b"defg").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"defg");
        let names: Vec<_> = fs::read_dir(path.parent().unwrap()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.bin")]);
        fs::remove_dir_all(&dir).unwrap();
    }
}
