//! The binary as a child process: exit status and output, optionally under an address-space
//! limit (`setrlimit(RLIMIT_AS)` before `exec`), which bounds its peak memory from above: an
//! allocation past the limit fails and the child aborts instead of exiting with its own code.
//! (`wait4`'s `ru_maxrss` cannot measure it here: Linux carries the forking test process's peak
//! into the child's across `exec`.)

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What a child did.
#[derive(Debug)]
pub struct Outcome {
    /// Exit code, when it exited.
    pub code: Option<i32>,
    /// The signal that ended it, when one did.
    pub signal: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// The binary under test.
pub fn binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_altruist"))
}

/// A fresh empty folder under the system temporary folder, removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    /// A folder named for `name` and this process.
    pub fn new(name: &str) -> Scratch {
        let p = std::env::temp_dir().join(format!("altruist-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Scratch(p)
    }

    /// `self / rel`.
    pub fn join(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Every path under `dir` with its size, sorted: what a command wrote, compared before and after.
pub fn listing(dir: &Path) -> Vec<(PathBuf, u64)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let meta = std::fs::symlink_metadata(e.path()).unwrap();
            if meta.is_dir() {
                stack.push(e.path());
            }
            out.push((e.path(), if meta.is_file() { meta.len() } else { 0 }));
        }
    }
    out.sort();
    out
}

/// A child started by [`spawn`].
pub struct Running {
    pid: libc::pid_t,
    stdout: std::thread::JoinHandle<String>,
    stderr: std::thread::JoinHandle<String>,
}

fn drain(mut r: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = r.read_to_end(&mut bytes);
        String::from_utf8_lossy(&bytes).into_owned()
    })
}

/// Starts the binary with `args` in `dir`, with extra environment `env`.
pub fn spawn(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Running {
    spawn_limited(dir, args, env, None)
}

/// [`spawn`], with at most `address_space` bytes of virtual memory for the child.
pub fn spawn_limited(dir: &Path, args: &[&str], env: &[(&str, &str)], address_space: Option<u64>) -> Running {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(binary());
    cmd.args(args).current_dir(dir).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    if let Some(bytes) = address_space {
        // One malloc arena: glibc reserves 64 MB of address space for each thread's arena as the
        // thread first contends (4 threads: 240 MB reserved for 43 MB used), so whether a limited
        // child ran out depended on its threads' timing, not on its memory. With one arena the
        // address space is what the child uses.
        cmd.env("MALLOC_ARENA_MAX", "1");
        let limit = libc::rlimit { rlim_cur: bytes as libc::rlim_t, rlim_max: bytes as libc::rlim_t };
        // SAFETY: setrlimit is async-signal-safe and touches only the child.
        unsafe {
            cmd.pre_exec(move || {
                if libc::setrlimit(libc::RLIMIT_AS, &limit) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            });
        }
    }
    let mut child = cmd.spawn().unwrap();
    let stdout = drain(child.stdout.take().unwrap());
    let stderr = drain(child.stderr.take().unwrap());
    // The child is reaped below with wait4, never through `child`.
    let pid = child.id() as libc::pid_t;
    std::mem::forget(child);
    Running { pid, stdout, stderr }
}

impl Running {
    /// Sends `signal`.
    pub fn signal(&self, signal: i32) {
        // SAFETY: sending a signal to our own child.
        unsafe { libc::kill(self.pid, signal) };
    }

    /// Waits for the child, killing it after `limit` (a hang guard, not a speed check).
    pub fn wait(self, limit: Duration) -> Outcome {
        let started = Instant::now();
        let mut status = 0;
        // SAFETY: rusage is plain data.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        loop {
            // SAFETY: waiting for our own child with valid pointers.
            let r = unsafe { libc::wait4(self.pid, &mut status, libc::WNOHANG, &mut usage) };
            if r == self.pid {
                break;
            }
            assert!(r == 0, "wait4 failed");
            if started.elapsed() > limit {
                self.signal(libc::SIGKILL);
                // SAFETY: as above, blocking this time.
                unsafe { libc::wait4(self.pid, &mut status, 0, &mut usage) };
                panic!("the child did not finish within {limit:?}: {}", self.stderr.join().unwrap_or_default());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let exited = libc::WIFEXITED(status);
        Outcome {
            code: exited.then(|| libc::WEXITSTATUS(status)),
            signal: libc::WIFSIGNALED(status).then(|| libc::WTERMSIG(status)),
            stdout: self.stdout.join().unwrap(),
            stderr: self.stderr.join().unwrap(),
        }
    }
}

/// Runs the binary to its end (at most a minute).
pub fn run(dir: &Path, args: &[&str]) -> Outcome {
    spawn(dir, args, &[]).wait(Duration::from_secs(60))
}

/// [`run`] under an address-space limit of `bytes`.
pub fn run_limited(dir: &Path, args: &[&str], bytes: u64) -> Outcome {
    spawn_limited(dir, args, &[], Some(bytes)).wait(Duration::from_secs(60))
}
