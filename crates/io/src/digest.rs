//! Outputs that prove themselves: SHA-256 digests of the files a command wrote, recorded beside
//! them, and [`verify_dir`], which recomputes them.
//!
//! - A JSON file the project writes (`summary.json`, `timing.json`, a shard manifest) is *sealed*
//!   ([`seal_json`]): its last key, `"self_sha256"`, holds the SHA-256 of the file's own bytes with
//!   that value written as 64 zeros. Any byte changed anywhere in it, the digest included, breaks
//!   the seal.
//! - `summary.json` also lists, under `"files"`, the SHA-256 of every other file the command wrote
//!   into its folder ([`digests_in`]).
//! - A shard manifest records the SHA-256 of its rows file (`"rows_sha256"`), checked by
//!   `altruist sweep merge` and [`verify_dir`].

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// The key of a JSON file's own digest, its last key.
pub const SELF_KEY: &str = "self_sha256";

/// The key of `summary.json`'s digests of the files beside it.
pub const FILES_KEY: &str = "files";

const ZEROS: &str = "0000000000000000000000000000000000000000000000000000000000000000";

/// The SHA-256 of `bytes`, as 64 lower-case hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut hex = String::with_capacity(64);
    for b in digest {
        let _ = write!(hex, "{b:02x}");
    }
    hex
}

/// The SHA-256 of the file at `path`, read whole.
pub fn file_sha256(path: &Path) -> std::io::Result<String> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    std::io::copy(&mut file, &mut hasher)?;
    let mut hex = String::with_capacity(64);
    for b in hasher.finalize() {
        let _ = write!(hex, "{b:02x}");
    }
    Ok(hex)
}

/// Adds `"self_sha256"` as the last key of `text`, a JSON object written by `serde_json`
/// (pretty or not, with or without a final newline), and returns the sealed text.
pub fn seal_json(text: &str) -> String {
    let body = text.trim_end();
    let Some(open) = body.strip_suffix('}') else { return text.to_owned() };
    let inner = open.trim_end();
    let pretty = text.contains('\n');
    let comma = if inner.ends_with('{') { "" } else { "," };
    let (indent, close) = if pretty { ("\n  ", "\n}") } else { ("", "}") };
    let tail = &text[body.len()..];
    let with_zeros = format!("{inner}{comma}{indent}\"{SELF_KEY}\": \"{ZEROS}\"{close}{tail}");
    let digest = sha256_hex(with_zeros.as_bytes());
    with_zeros.replacen(&format!("\"{SELF_KEY}\": \"{ZEROS}\""), &format!("\"{SELF_KEY}\": \"{digest}\""), 1)
}

/// Whether `text` carries a seal.
pub fn is_sealed(text: &str) -> bool {
    text.contains(&format!("\"{SELF_KEY}\": \""))
}

/// Checks the seal of `text`: `Ok` when its digest is that of its bytes with the digest zeroed.
pub fn check_seal(text: &str) -> Result<(), String> {
    let key = format!("\"{SELF_KEY}\": \"");
    let Some(at) = text.rfind(&key) else { return Err(format!("no \"{SELF_KEY}\"")) };
    let start = at + key.len();
    let recorded = text.get(start..start + 64).ok_or_else(|| format!("a cut \"{SELF_KEY}\""))?;
    let zeroed = format!("{}{ZEROS}{}", &text[..start], &text[start + 64..]);
    let actual = sha256_hex(zeroed.as_bytes());
    if actual == recorded { Ok(()) } else { Err(format!("its SHA-256 is {actual}, it records {recorded}")) }
}

/// The SHA-256 of every file this process wrote into `dir` (by its name, sorted), `except` those
/// named: files already in place and files waiting for the open transaction's commit alike.
pub fn digests_in(dir: &Path, except: &[&str]) -> std::io::Result<BTreeMap<String, String>> {
    let mut digests = BTreeMap::new();
    for (readable, dest) in crate::write::written_into(dir) {
        let Some(name) = dest.file_name().and_then(|n| n.to_str()) else { continue };
        if except.contains(&name) {
            continue;
        }
        digests.insert(name.to_owned(), file_sha256(&readable)?);
    }
    Ok(digests)
}

/// `text`, a JSON object (a `summary.json`), with the `"files"` this process wrote into `dir`
/// (but `name`, the file `text` goes into) and sealed ([`seal_json`]).
pub fn seal_summary(dir: &Path, name: &str, text: &str) -> std::io::Result<String> {
    let files = digests_in(dir, &[name])?;
    Ok(seal_json(&append_key(text, FILES_KEY, &files)))
}

/// Adds `key: value` as the last key of `text`, a JSON object written by `serde_json`.
fn append_key(text: &str, key: &str, files: &BTreeMap<String, String>) -> String {
    let body = text.trim_end();
    let Some(open) = body.strip_suffix('}') else { return text.to_owned() };
    let inner = open.trim_end();
    let pretty = text.contains('\n');
    let comma = if inner.ends_with('{') { "" } else { "," };
    let tail = &text[body.len()..];
    let entries: Vec<String> = files.iter().map(|(k, v)| format!("{}: \"{v}\"", json_string(k))).collect();
    if pretty {
        let value =
            if entries.is_empty() { "{}".to_owned() } else { format!("{{\n    {}\n  }}", entries.join(",\n    ")) };
        format!("{inner}{comma}\n  \"{key}\": {value}\n}}{tail}")
    } else {
        format!("{inner}{comma}\"{key}\":{{{}}}}}{tail}", entries.join(","))
    }
}

fn json_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| format!("\"{s}\""))
}

/// What [`verify_dir`] found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Verified {
    /// Files whose digest matched, by path.
    pub checked: Vec<PathBuf>,
    /// Files in the folder that no record covers (not an error: e.g. a user's notes).
    pub unrecorded: Vec<PathBuf>,
}

/// Why [`verify_dir`] failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum VerifyError {
    /// The folder cannot be read or holds no record to check.
    #[error("{path}: {message}")]
    Unreadable {
        /// The folder or file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A file does not match its record.
    #[error("{path}: {message}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What differs.
        message: String,
    },
}

/// Rechecks a results folder: the seal of every sealed JSON file, the `"files"` of
/// `summary.json`, and the `"rows_sha256"` of every shard manifest. The first mismatch is the
/// error; a folder with nothing recorded is one too.
pub fn verify_dir(dir: &Path) -> Result<Verified, VerifyError> {
    let unreadable = |path: &Path, e: &dyn std::fmt::Display| VerifyError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mismatch = |path: &Path, message: String| VerifyError::Mismatch { path: path.to_path_buf(), message };
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| unreadable(dir, &e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    names.sort();
    let mut covered: Vec<PathBuf> = Vec::new();
    let mut checked = Vec::new();
    let mut sealed_any = false;
    for path in names.iter().filter(|p| p.extension().is_some_and(|e| e == "json")) {
        let text = std::fs::read_to_string(path).map_err(|e| unreadable(path, &e))?;
        if !is_sealed(&text) {
            continue;
        }
        sealed_any = true;
        check_seal(&text).map_err(|m| mismatch(path, format!("changed since it was written: {m}")))?;
        covered.push(path.clone());
        checked.push(path.clone());
        let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| unreadable(path, &e))?;
        let mut recorded: Vec<(String, String)> = Vec::new();
        if let Some(files) = value.get(FILES_KEY).and_then(|f| f.as_object()) {
            recorded.extend(files.iter().filter_map(|(k, v)| Some((k.clone(), v.as_str()?.to_owned()))));
        }
        if let (Some(rows), Some(sha)) =
            (value.get("rows").and_then(|r| r.as_str()), value.get("rows_sha256").and_then(|r| r.as_str()))
        {
            recorded.push((rows.to_owned(), sha.to_owned()));
        }
        for (name, want) in recorded {
            let file = dir.join(&name);
            let got = file_sha256(&file)
                .map_err(|e| mismatch(&file, format!("recorded in {}, but {e}", display_name(path))))?;
            if got != want {
                return Err(mismatch(
                    &file,
                    format!("SHA-256 {got}, but {} records {want}: the file changed", display_name(path)),
                ));
            }
            covered.push(file.clone());
            checked.push(file);
        }
    }
    if !sealed_any {
        return Err(unreadable(dir, &"no summary.json or manifest with recorded SHA-256 digests to check"));
    }
    checked.sort();
    checked.dedup();
    let unrecorded = names.into_iter().filter(|n| !covered.contains(n)).collect();
    Ok(Verified { checked, unrecorded })
}

fn display_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_digest_of_abc_is_the_standard_one() {
        // FIPS 180-2's example.
        assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }

    #[test]
    fn a_seal_breaks_on_any_changed_byte() {
        let text = "{\n  \"a\": 1,\n  \"b\": [\n    2\n  ]\n}\n";
        let sealed = seal_json(text);
        assert!(sealed.ends_with("\"\n}\n"), "{sealed}");
        let v: serde_json::Value = serde_json::from_str(&sealed).unwrap();
        assert_eq!(v["a"], 1);
        assert_eq!(check_seal(&sealed), Ok(()));
        for i in 0..sealed.len() {
            let mut bytes = sealed.clone().into_bytes();
            bytes[i] = if bytes[i] == b'7' { b'8' } else { b'7' };
            let changed = String::from_utf8(bytes).unwrap();
            assert!(check_seal(&changed).is_err(), "byte {i} changed unnoticed");
        }
        assert_eq!(check_seal(&seal_json("{}")), Ok(()));
        let mut files = BTreeMap::new();
        files.insert("runs.csv".to_string(), "ab".repeat(32));
        let with = append_key("{\n  \"a\": 1\n}\n", FILES_KEY, &files);
        let v: serde_json::Value = serde_json::from_str(&with).unwrap();
        assert_eq!(v["files"]["runs.csv"], "ab".repeat(32));
    }
}
