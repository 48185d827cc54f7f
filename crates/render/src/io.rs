//! Whole-file writes, through the workspace's one atomic writer (`altruist-io`): a temporary file
//! beside the destination, then a rename, so that a reader never sees half a picture.

use std::path::Path;

use crate::RenderError;

pub(crate) fn io_error(path: &Path, source: std::io::Error) -> RenderError {
    RenderError::Io { path: path.to_path_buf(), source }
}

pub(crate) fn write_error(path: &Path, e: altruist_io::WriteError) -> RenderError {
    match e {
        altruist_io::WriteError::Io { path, error } => RenderError::Io { path, source: error },
        other => io_error(path, std::io::Error::other(other.to_string())),
    }
}

/// Writes `bytes` to `path` whole (creating its folder).
pub(crate) fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    altruist_io::write_atomic(path, bytes).map_err(|e| write_error(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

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
