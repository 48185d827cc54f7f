//! Reads that cannot hang or take the machine: regular files only, and at most a given size.

use std::fs::{File, Metadata};
use std::io::{self, Read};
use std::path::Path;

/// Largest scenario TOML file read (16 MiB): a scenario with a million start positions is about
/// 30 MB of text, so anything bigger is refused before it is read.
pub const MAX_SCENARIO_FILE_BYTES: u64 = 16 << 20;

/// Largest map file read (1 GiB): a 2^28-cell PGM (`P5`) is 256 MiB, its plain form (`P2`) about
/// four times that.
pub const MAX_MAP_FILE_BYTES: u64 = 1 << 30;

/// What a path that is not a regular file is, for the error message.
fn kind_of(meta: &Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

fn not_regular(meta: &Metadata) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, format!("is {}, not a regular file", kind_of(meta)))
}

fn too_large(size: u64, cap: u64) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, format!("is {} bytes, above the limit of {cap} bytes", size))
}

/// Opens `path` for reading without blocking on a FIFO (on Unix), and checks that what was opened
/// is a regular file.
fn open_regular(path: &Path) -> io::Result<File> {
    // The type is checked before opening (opening a FIFO for reading waits for a writer) and
    // again on the opened file (the path may have changed in between).
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    Ok(file)
}

/// Reads the whole of `path`, refusing (with an `InvalidInput` error) anything that is not a
/// regular file (a FIFO, a device, a folder: checked by type, symlinks followed, before reading)
/// and files longer than `cap` bytes (checked by size before reading, and while reading).
pub fn read_capped(path: &Path, cap: u64) -> io::Result<Vec<u8>> {
    let file = open_regular(path)?;
    let size = file.metadata()?.len();
    if size > cap {
        return Err(too_large(size, cap));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(cap.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(too_large(bytes.len() as u64, cap));
    }
    Ok(bytes)
}

/// The first `len` bytes of `path` (fewer if it is shorter), with the checks of [`read_capped`]
/// on its type: enough to read a header without reading the file.
pub fn read_head(path: &Path, len: u64) -> io::Result<Vec<u8>> {
    let file = open_regular(path)?;
    let mut bytes = Vec::new();
    file.take(len).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// The size of the regular file at `path`, or the error [`read_capped`] would give for its type.
pub fn regular_file_len(path: &Path) -> io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    Ok(meta.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("altruist-io-read-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn reads_small_files_and_refuses_large_ones() {
        let d = dir("size");
        let p = d.join("a.txt");
        std::fs::write(&p, b"hello").unwrap();
        assert_eq!(read_capped(&p, 5).unwrap(), b"hello");
        let err = read_capped(&p, 4).unwrap_err();
        assert_eq!(err.to_string(), "is 5 bytes, above the limit of 4 bytes");
        assert_eq!(read_head(&p, 2).unwrap(), b"he");
        assert_eq!(regular_file_len(&p).unwrap(), 5);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn refuses_devices_folders_and_fifos_by_type() {
        let err = read_capped(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert_eq!(err.to_string(), "is a character device, not a regular file");
        let d = dir("types");
        assert_eq!(read_capped(&d, 10).unwrap_err().to_string(), "is a folder, not a regular file");
        let link = d.join("zero.toml");
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        assert_eq!(read_head(&link, 10).unwrap_err().to_string(), "is a character device, not a regular file");
        let fifo = d.join("pipe.toml");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        #[allow(unsafe_code)]
        let made = unsafe { libc::mkfifo(c.as_ptr(), 0o600) };
        assert_eq!(made, 0);
        assert_eq!(read_capped(&fifo, 10).unwrap_err().to_string(), "is a FIFO (named pipe), not a regular file");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
