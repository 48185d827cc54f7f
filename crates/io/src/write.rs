//! Output that is never a lie: every file is written to a temporary name beside its destination
//! and renamed into place whole; the files of one command are renamed together under a journal, so
//! that an interruption leaves the previous set or the new one, never a mix.
//!
//! Names on disk, in the destination's folder (`PID` is the writing process):
//!
//! * `.NAME.altruist-PID-N.tmp`: the file `NAME` being written;
//! * `.altruist-PID.commit`: the journal of a [`Transaction`] being committed, one line
//!   `TEMPORARY<TAB>DESTINATION` per file, in every folder the set touches.
//!
//! [`clean_stale`] (called on the first write into a folder) removes the temporaries of processes
//! that are gone and finishes their committed journals, so the next run into a folder leaves
//! neither a stale temporary nor a half-renamed set. [`interrupt`] removes this process's
//! temporaries (the binary calls it on SIGINT and SIGTERM).

use std::collections::HashSet;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use thiserror::Error;

/// Errors of the output functions.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum WriteError {
    /// A destination without a file name.
    #[error("{0}: not a file name")]
    NoFileName(PathBuf),
    /// An I/O failure, with the path concerned (the error is in the message, not a `source`, so
    /// that chains of causes do not repeat it).
    #[error("{path}: {error}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// The underlying error.
        error: io::Error,
    },
    /// A destination of the set is a folder: nothing of the set was renamed.
    #[error("{0}: is a folder, cannot be replaced by a file")]
    DestinationIsFolder(PathBuf),
    /// The process is being interrupted: nothing more is written.
    #[error("interrupted")]
    Interrupted,
    /// A transaction is already open in this process.
    #[error("an output transaction is already open")]
    TransactionOpen,
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> WriteError + '_ {
    move |error| WriteError::Io { path: path.to_path_buf(), error }
}

/// This process's temporaries and its open transaction.
struct Registry {
    /// Temporaries created and not yet renamed or removed.
    live: Vec<PathBuf>,
    /// Folders already cleaned of stale temporaries.
    cleaned: Vec<PathBuf>,
    /// Set by [`interrupt`]: nothing more is created or renamed.
    interrupted: bool,
    /// The open transaction's files, `(temporary, destination)`.
    deferred: Option<Vec<(PathBuf, PathBuf)>>,
    /// Counter that makes temporary names unique within the process.
    next: u64,
    /// Folders created for the open transaction's files, removed again (when empty) if it fails.
    created: Vec<PathBuf>,
    /// Every destination this process wrote (in place or deferred), for [`written_into`].
    written: Vec<PathBuf>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    live: Vec::new(),
    cleaned: Vec::new(),
    interrupted: false,
    deferred: None,
    next: 0,
    created: Vec::new(),
    written: Vec::new(),
});

fn registry() -> MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn sync_folder(dir: &Path) {
    // Makes renames durable where folders can be synced (best effort elsewhere).
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// A file being written under a temporary name beside `dest`; [`TempFile::persist`] renames it
/// into place, dropping it removes it.
#[derive(Debug)]
pub struct TempFile {
    tmp: PathBuf,
    dest: PathBuf,
    file: Option<File>,
}

impl TempFile {
    /// Creates the temporary file for `dest` (and `dest`'s folder if missing), after cleaning that
    /// folder of the stale temporaries of dead processes.
    pub fn create(dest: &Path) -> Result<TempFile, WriteError> {
        let name = dest.file_name().ok_or_else(|| WriteError::NoFileName(dest.to_path_buf()))?;
        let dir = folder_of(dest);
        if !dir.is_dir() {
            // The missing folders, outermost first, so that a failed transaction can remove them.
            let missing: Vec<PathBuf> = dir
                .ancestors()
                .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
                .map(Path::to_path_buf)
                .collect();
            fs::create_dir_all(dir).map_err(io_err(dir))?;
            let mut reg = registry();
            if reg.deferred.is_some() {
                reg.created.extend(missing.into_iter().rev());
            }
        }
        let first_time = {
            let mut reg = registry();
            let seen = reg.cleaned.iter().any(|d| d == dir);
            if !seen {
                reg.cleaned.push(dir.to_path_buf());
            }
            !seen
        };
        if first_time {
            // Best effort: a folder that cannot be listed is reported by the create below.
            let _ = clean_stale(dir);
        }
        let mut reg = registry();
        if reg.interrupted {
            return Err(WriteError::Interrupted);
        }
        reg.next += 1;
        let tmp = dir.join(format!(".{}.altruist-{}-{}.tmp", name.to_string_lossy(), std::process::id(), reg.next));
        let file = File::options().write(true).create_new(true).open(&tmp).map_err(io_err(&tmp))?;
        reg.live.push(tmp.clone());
        Ok(TempFile { tmp, dest: dest.to_path_buf(), file: Some(file) })
    }

    /// The destination.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Flushes the file to disk and renames it over its destination; inside an open
    /// [`Transaction`], the rename waits for [`Transaction::commit`].
    pub fn persist(mut self) -> Result<(), WriteError> {
        let Some(file) = self.file.take() else { return Err(WriteError::Interrupted) };
        let synced = file.sync_all();
        drop(file);
        let mut reg = registry();
        let result = synced.map_err(io_err(&self.tmp)).and_then(|()| {
            if reg.interrupted {
                return Err(WriteError::Interrupted);
            }
            if !reg.written.contains(&self.dest) {
                reg.written.push(self.dest.clone());
            }
            if let Some(deferred) = &mut reg.deferred {
                deferred.push((self.tmp.clone(), self.dest.clone()));
                return Ok(false);
            }
            fs::rename(&self.tmp, &self.dest).map_err(io_err(&self.dest))?;
            Ok(true)
        });
        match result {
            Ok(false) => Ok(()),
            Ok(true) => {
                reg.live.retain(|p| *p != self.tmp);
                drop(reg);
                sync_folder(folder_of(&self.dest));
                Ok(())
            }
            Err(e) => {
                let _ = fs::remove_file(&self.tmp);
                reg.live.retain(|p| *p != self.tmp);
                Err(e)
            }
        }
    }
}

impl Write for TempFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(io::Error::other("the temporary file is closed")),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let mut reg = registry();
            let _ = fs::remove_file(&self.tmp);
            reg.live.retain(|p| *p != self.tmp);
        }
    }
}

/// Every file this process wrote into `dir`, in the order first written: `(where its bytes are
/// now, its destination)` — the temporary name while the open transaction has not committed it.
pub(crate) fn written_into(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let reg = registry();
    reg.written
        .iter()
        .filter(|d| folder_of(d) == dir)
        .map(|d| {
            let pending = reg.deferred.as_ref().and_then(|p| p.iter().rev().find(|(_, dest)| dest == d));
            (pending.map_or_else(|| d.clone(), |(tmp, _)| tmp.clone()), d.clone())
        })
        .collect()
}

/// Writes `contents` to `dest` whole: a temporary file beside it, flushed to disk, renamed over
/// `dest` (at the commit of the open [`Transaction`], if any). On failure nothing is left.
pub fn write_atomic(dest: &Path, contents: &[u8]) -> Result<(), WriteError> {
    let mut tmp = TempFile::create(dest)?;
    tmp.write_all(contents).map_err(io_err(dest))?;
    tmp.persist()
}

/// The files of one command, made visible together: while it is open, every
/// [`TempFile::persist`] (and so [`write_atomic`]) of this process waits for
/// [`Transaction::commit`]. Dropped without a commit, its files are removed.
#[derive(Debug)]
pub struct Transaction {
    open: bool,
}

impl Transaction {
    /// Opens the transaction (one at a time per process).
    pub fn begin() -> Result<Transaction, WriteError> {
        let mut reg = registry();
        if reg.deferred.is_some() {
            return Err(WriteError::TransactionOpen);
        }
        reg.deferred = Some(Vec::new());
        Ok(Transaction { open: true })
    }

    /// Renames every file of the set into place. With more than one file, a journal listing them
    /// is written first into each folder concerned, so that a process killed during the renames
    /// has its set finished by the next [`clean_stale`] of any of those folders. Returns the
    /// destinations, in the order they were written.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, WriteError> {
        self.open = false;
        let mut reg = registry();
        let pairs = reg.deferred.take().unwrap_or_default();
        if reg.interrupted {
            remove_temporaries(&mut reg, &pairs);
            return Err(WriteError::Interrupted);
        }
        let result = commit_pairs(&pairs);
        if result.is_err() {
            remove_temporaries(&mut reg, &pairs);
        }
        let tmps: HashSet<&PathBuf> = pairs.iter().map(|(t, _)| t).collect();
        reg.live.retain(|p| !tmps.contains(p));
        reg.created.clear();
        result.map(|()| pairs.into_iter().map(|(_, d)| d).collect())
    }
}

impl Drop for Transaction {
    fn drop(&mut self) {
        if self.open {
            let mut reg = registry();
            let pairs = reg.deferred.take().unwrap_or_default();
            remove_temporaries(&mut reg, &pairs);
        }
    }
}

fn remove_temporaries(reg: &mut Registry, pairs: &[(PathBuf, PathBuf)]) {
    for (tmp, _) in pairs {
        let _ = fs::remove_file(tmp);
        reg.live.retain(|p| p != tmp);
    }
    remove_created(reg);
}

/// Removes the folders the transaction created, innermost first, if they are empty.
fn remove_created(reg: &mut Registry) {
    for dir in std::mem::take(&mut reg.created).iter().rev() {
        let _ = fs::remove_dir(dir);
    }
}

fn journal_name(pid: u32) -> String {
    format!(".altruist-{pid}.commit")
}

/// Test hook: `ALTRUIST_FAULT_AFTER_RENAMES=N` makes the process abort (as a `kill -9` would stop
/// it) after the N-th rename of a multi-file commit, so that tests can check the recovery.
fn fault_after() -> Option<usize> {
    std::env::var("ALTRUIST_FAULT_AFTER_RENAMES").ok().and_then(|v| v.parse().ok())
}

fn commit_pairs(pairs: &[(PathBuf, PathBuf)]) -> Result<(), WriteError> {
    // A rename over a folder is the one failure the renames can meet one by one: refuse it before
    // any file of the set moves.
    if let Some((_, dest)) = pairs.iter().find(|(_, d)| fs::symlink_metadata(d).is_ok_and(|m| m.is_dir())) {
        return Err(WriteError::DestinationIsFolder(dest.clone()));
    }
    if let [(tmp, dest)] = pairs {
        fs::rename(tmp, dest).map_err(io_err(dest))?;
        sync_folder(folder_of(dest));
        return Ok(());
    }
    let mut folders: Vec<&Path> = Vec::new();
    for (_, dest) in pairs {
        let dir = folder_of(dest);
        if !folders.contains(&dir) {
            folders.push(dir);
        }
    }
    let mut text = String::new();
    for (tmp, dest) in pairs {
        let (Ok(tmp), Ok(dest)) = (std::path::absolute(tmp), std::path::absolute(dest)) else { continue };
        if let (Some(t), Some(d)) = (tmp.to_str(), dest.to_str())
            && !t.contains(['\t', '\n'])
            && !d.contains(['\t', '\n'])
        {
            text.push_str(&format!("{t}\t{d}\n"));
        }
    }
    let pid = std::process::id();
    let mut journals = Vec::new();
    for dir in &folders {
        let journal = dir.join(journal_name(pid));
        let staging = dir.join(format!("{}.tmp", journal_name(pid)));
        let written = (|| {
            let mut f = File::create(&staging)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
            fs::rename(&staging, &journal)
        })();
        if let Err(e) = written {
            let _ = fs::remove_file(&staging);
            for j in &journals {
                let _ = fs::remove_file(j);
            }
            return Err(WriteError::Io { path: journal, error: e });
        }
        sync_folder(dir);
        journals.push(journal);
    }
    // From here the set is decided: a failure is finished by the next clean of these folders.
    let fault = fault_after();
    for (k, (tmp, dest)) in pairs.iter().enumerate() {
        if fault == Some(k) {
            std::process::abort();
        }
        fs::rename(tmp, dest).map_err(io_err(dest))?;
    }
    for dir in &folders {
        sync_folder(dir);
    }
    for j in &journals {
        let _ = fs::remove_file(j);
    }
    Ok(())
}

/// Removes every temporary this process has open and refuses further writes; returns how many
/// were removed. A commit in progress finishes first. Meant for SIGINT and SIGTERM handlers
/// (run from a thread, not from the signal handler itself).
pub fn interrupt() -> usize {
    let mut reg = registry();
    reg.interrupted = true;
    let live = std::mem::take(&mut reg.live);
    reg.deferred = None;
    for tmp in &live {
        let _ = fs::remove_file(tmp);
    }
    remove_created(&mut reg);
    live.len()
}

/// What [`clean_stale`] did in a folder.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Cleaned {
    /// Stale temporary files removed.
    pub removed: usize,
    /// Files of interrupted commits renamed into place.
    pub finished: usize,
}

/// Whether the process `pid` is running (on Unix; elsewhere every process counts as running, so
/// nothing is removed).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else { return false };
        if pid <= 0 {
            return true;
        }
        // SAFETY: signal 0 only checks that the process exists.
        #[allow(unsafe_code)]
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        true
    }
}

fn digits(s: &str) -> Option<u32> {
    (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())).then(|| s.parse().ok()).flatten()
}

/// A name this crate (or an earlier altruist) writes in a folder, with the writing process.
#[derive(Debug, PartialEq)]
enum Owned {
    Journal(u32),
    Temporary(u32),
}

fn owner(name: &str) -> Option<Owned> {
    if let Some(pid) = name.strip_prefix(".altruist-").and_then(|r| r.strip_suffix(".commit")).and_then(digits) {
        return Some(Owned::Journal(pid));
    }
    if !name.starts_with('.') {
        return None;
    }
    if let Some(stem) = name.strip_suffix(".tmp") {
        if let Some(at) = stem.rfind("altruist-") {
            let rest = &stem[at + "altruist-".len()..];
            let pid = rest.split_once('-').map_or_else(|| rest.strip_suffix(".commit"), |(p, n)| digits(n).map(|_| p));
            return pid.and_then(digits).map(Owned::Temporary);
        }
        // Earlier pictures: `.NAME.PID.tmp`.
        return stem.rsplit_once('.').and_then(|(_, pid)| digits(pid)).map(Owned::Temporary);
    }
    // Earlier result files: `.NAME.tmp.PID`.
    let (stem, pid) = name.rsplit_once('.')?;
    stem.ends_with(".tmp").then(|| digits(pid).map(Owned::Temporary)).flatten()
}

/// Whether `(tmp, dest)` from the journal of `pid` is a pair this crate wrote: the temporary of
/// `dest`, beside it.
fn honoured(pid: u32, tmp: &Path, dest: &Path) -> bool {
    let (Some(t), Some(d)) = (tmp.file_name().and_then(|n| n.to_str()), dest.file_name().and_then(|n| n.to_str()))
    else {
        return false;
    };
    let prefix = format!(".{d}.altruist-{pid}-");
    tmp.parent() == dest.parent()
        && t.strip_prefix(&prefix).and_then(|r| r.strip_suffix(".tmp")).and_then(digits).is_some()
}

/// Finishes the commits and removes the temporaries that processes no longer running left in
/// `dir`: a journal's files are renamed into place (the set was decided), other temporaries
/// removed. Temporaries of running processes are left alone.
pub fn clean_stale(dir: &Path) -> io::Result<Cleaned> {
    let mut cleaned = Cleaned::default();
    let entries: Vec<String> = match fs::read_dir(dir) {
        Ok(rd) => rd.filter_map(|e| e.ok()).filter_map(|e| e.file_name().into_string().ok()).collect(),
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(cleaned),
        Err(e) => return Err(e),
    };
    for name in &entries {
        if let Some(Owned::Journal(pid)) = owner(name)
            && !alive(pid)
        {
            let journal = dir.join(name);
            let text = crate::read::read_capped(&journal, 1 << 20).unwrap_or_default();
            for line in String::from_utf8_lossy(&text).lines() {
                let Some((tmp, dest)) = line.split_once('\t') else { continue };
                let (tmp, dest) = (Path::new(tmp), Path::new(dest));
                if honoured(pid, tmp, dest) && tmp.is_file() && fs::rename(tmp, dest).is_ok() {
                    cleaned.finished += 1;
                }
            }
            let _ = fs::remove_file(&journal);
        }
    }
    for name in &entries {
        if let Some(Owned::Temporary(pid)) = owner(name)
            && !alive(pid)
            && fs::remove_file(dir.join(name)).is_ok()
        {
            cleaned.removed += 1;
        }
    }
    Ok(cleaned)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("altruist-io-write-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        v.sort();
        v
    }

    /// A process id that is not running: a child that has exited and been waited for.
    fn dead_pid() -> u32 {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        pid
    }

    #[test]
    fn names_are_recognised_with_their_process() {
        assert_eq!(owner(".runs.csv.altruist-12-3.tmp"), Some(Owned::Temporary(12)));
        assert_eq!(owner(".altruist-12.commit"), Some(Owned::Journal(12)));
        assert_eq!(owner(".altruist-12.commit.tmp"), Some(Owned::Temporary(12)));
        assert_eq!(owner(".g.gif.4021.tmp"), Some(Owned::Temporary(4021)));
        assert_eq!(owner(".runs.csv.tmp.77"), Some(Owned::Temporary(77)));
        assert_eq!(owner("runs.csv"), None);
        assert_eq!(owner(".notes.tmp"), None);
        assert_eq!(owner("a.12.tmp"), None);
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed_and_live_ones_kept() {
        let d = dir("stale");
        let dead = dead_pid();
        let own = std::process::id();
        for name in
            [format!(".g.gif.altruist-{dead}-1.tmp"), format!(".g.gif.{dead}.tmp"), format!(".s.json.tmp.{dead}")]
        {
            fs::write(d.join(name), b"x").unwrap();
        }
        fs::write(d.join(format!(".g.gif.altruist-{own}-99.tmp")), b"x").unwrap();
        fs::write(d.join("keep.gif"), b"x").unwrap();
        assert_eq!(clean_stale(&d).unwrap(), Cleaned { removed: 3, finished: 0 });
        assert_eq!(entries(&d), [format!(".g.gif.altruist-{own}-99.tmp"), "keep.gif".into()]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_journal_of_a_dead_process_is_finished() {
        let d = dir("journal");
        let dead = dead_pid();
        fs::write(d.join("runs.csv"), b"new").unwrap();
        fs::write(d.join("summary.json"), b"old").unwrap();
        let tmp = d.join(format!(".summary.json.altruist-{dead}-2.tmp"));
        fs::write(&tmp, b"new").unwrap();
        let stranger = d.join("elsewhere");
        let text = format!(
            "{}\t{}\n{}\t{}\n{}\t{}\n",
            d.join(format!(".runs.csv.altruist-{dead}-1.tmp")).display(),
            d.join("runs.csv").display(),
            tmp.display(),
            d.join("summary.json").display(),
            tmp.display(),
            stranger.display(),
        );
        fs::write(d.join(format!(".altruist-{dead}.commit")), text).unwrap();
        assert_eq!(clean_stale(&d).unwrap(), Cleaned { removed: 0, finished: 1 });
        assert_eq!(entries(&d), ["runs.csv", "summary.json"]);
        assert_eq!(fs::read(d.join("summary.json")).unwrap(), b"new");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn whole_writes_and_transactions() {
        // One test, since transactions are per process.
        let d = dir("tx");
        write_atomic(&d.join("sub").join("a.txt"), b"abc").unwrap();
        write_atomic(&d.join("sub").join("a.txt"), b"defg").unwrap();
        assert_eq!(fs::read(d.join("sub/a.txt")).unwrap(), b"defg");
        assert_eq!(entries(&d.join("sub")), ["a.txt"]);
        assert!(matches!(write_atomic(Path::new("/"), b"x"), Err(WriteError::NoFileName(_))));

        let tx = Transaction::begin().unwrap();
        assert!(matches!(Transaction::begin(), Err(WriteError::TransactionOpen)));
        write_atomic(&d.join("x.csv"), b"1").unwrap();
        write_atomic(&d.join("y.json"), b"2").unwrap();
        assert!(!d.join("x.csv").exists(), "nothing is visible before the commit");
        write_atomic(&d.join("new").join("deeper").join("z.png"), b"3").unwrap();
        drop(tx);
        assert_eq!(entries(&d), ["sub"], "a dropped transaction leaves nothing, not even its folders");

        let tx = Transaction::begin().unwrap();
        write_atomic(&d.join("x.csv"), b"1").unwrap();
        write_atomic(&d.join("sub"), b"2").unwrap();
        assert!(matches!(tx.commit(), Err(WriteError::DestinationIsFolder(p)) if p == d.join("sub")));
        assert_eq!(entries(&d), ["sub"], "a set with a folder in the way renames nothing");

        let tx = Transaction::begin().unwrap();
        write_atomic(&d.join("x.csv"), b"1").unwrap();
        write_atomic(&d.join("sub").join("y.json"), b"2").unwrap();
        let written = tx.commit().unwrap();
        assert_eq!(written, [d.join("x.csv"), d.join("sub").join("y.json")]);
        assert_eq!(entries(&d), ["sub", "x.csv"]);
        assert_eq!(entries(&d.join("sub")), ["a.txt", "y.json"]);
        fs::remove_dir_all(&d).unwrap();
    }
}
