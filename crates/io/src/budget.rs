//! The memory budget from the process's real limit, for every front end (the command line, the
//! Python package, the viewer): the smallest of the address-space and data-segment limits
//! (`RLIMIT_AS`, `RLIMIT_DATA`, what `prlimit` and `ulimit -v` set), the memory limit of the
//! process's own cgroup (v2 `memory.max`, v1 `memory.limit_in_bytes`, what a container or a Slurm
//! job sets), and the machine's available memory (`MemAvailable`), each less what is already in
//! use where that is known, and then less a margin ([`MARGIN_DIVISOR`]).

use std::path::{Path, PathBuf};

/// The budget keeps this fraction of the tightest limit aside (1/4): the allocator's overhead,
/// thread stacks, the pictures and files written beside the estimated work.
pub const MARGIN_DIVISOR: u64 = 4;

/// Where a budget comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Budget {
    /// Bytes the work may take.
    pub bytes: u64,
    /// The limit it comes from, in words, e.g. `the address-space limit (RLIMIT_AS) of 2.1 GB`.
    pub source: String,
}

/// One limit the process is under: `(bytes still free under it, its description)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limit {
    /// Bytes the process may still take under this limit.
    pub free: u64,
    /// What the limit is, in words.
    pub what: String,
}

/// Bytes for people: `3.6 GB`, `512 MB`, `900 KB`, `12 bytes`.
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    match bytes {
        0..1_000 => format!("{bytes} bytes"),
        1_000..1_000_000 => format!("{:.0} KB", b / 1e3),
        1_000_000..1_000_000_000 => format!("{:.0} MB", b / 1e6),
        1_000_000_000..1_000_000_000_000 => format!("{:.1} GB", b / 1e9),
        _ => format!("{:.1} TB", b / 1e12),
    }
}

/// Every limit found on this machine for this process.
pub fn limits() -> Vec<Limit> {
    let mut found = Vec::new();
    #[cfg(unix)]
    {
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        let vm_size = status_kb(&status, "VmSize:").map(|kb| kb * 1024);
        let vm_data = status_kb(&status, "VmData:").map(|kb| kb * 1024);
        if let Some(max) = rlimit(libc::RLIMIT_AS as i32) {
            found.push(Limit {
                free: max.saturating_sub(vm_size.unwrap_or(0)),
                what: format!("the address-space limit (RLIMIT_AS, ulimit -v) of {}", human_bytes(max)),
            });
        }
        if let Some(max) = rlimit(libc::RLIMIT_DATA as i32) {
            found.push(Limit {
                free: max.saturating_sub(vm_data.unwrap_or(0)),
                what: format!("the data-segment limit (RLIMIT_DATA, ulimit -d) of {}", human_bytes(max)),
            });
        }
    }
    let cgroup = std::fs::read_to_string("/proc/self/cgroup").unwrap_or_default();
    found.extend(cgroup_limits(&cgroup, Path::new("/sys/fs/cgroup")));
    if let Some(kb) = status_kb(&std::fs::read_to_string("/proc/meminfo").unwrap_or_default(), "MemAvailable:") {
        let bytes = kb * 1024;
        found.push(Limit { free: bytes, what: format!("this machine's available memory ({})", human_bytes(bytes)) });
    }
    found
}

/// The default budget: the tightest of [`limits`] less the margin (half of 4 GiB where none is
/// found).
pub fn default_budget() -> Budget {
    budget_of(&limits())
}

/// The budget under `limits`: the tightest, less the margin.
pub fn budget_of(limits: &[Limit]) -> Budget {
    match limits.iter().min_by_key(|l| l.free) {
        Some(l) => Budget {
            bytes: l.free - l.free / MARGIN_DIVISOR,
            source: format!("{} less what is in use and a margin of a quarter", l.what),
        },
        None => Budget { bytes: 2 << 30, source: "2 GiB (no limit of this machine could be read)".into() },
    }
}

/// The memory limit work is checked against, as every front end states it: the bytes, and whether
/// they come from `--max-memory` (a flag of the user's) or from the process's [`default_budget`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryLimit {
    /// Bytes the work may take.
    pub bytes: u64,
    /// Whether the bytes were given with `--max-memory` (else they are the default budget).
    pub from_flag: bool,
}

impl MemoryLimit {
    /// The default budget of this process ([`default_budget`]).
    pub fn process_default() -> MemoryLimit {
        MemoryLimit { bytes: default_budget().bytes, from_flag: false }
    }

    /// A limit given as `--max-memory BYTES`.
    pub fn flag(bytes: u64) -> MemoryLimit {
        MemoryLimit { bytes, from_flag: true }
    }

    /// The limit in words: `--max-memory 67 MB`, or `the budget of 1.6 GB from the address-space
    /// limit (…) less what is in use and a margin of a quarter`.
    pub fn describe(&self) -> String {
        if self.from_flag {
            format!("--max-memory {}", human_bytes(self.bytes))
        } else {
            format!("the budget of {} from {}", human_bytes(self.bytes), default_budget().source)
        }
    }

    /// Refuses `what`, estimated at `bytes`, above this limit.
    pub fn check(&self, what: &str, bytes: u64) -> Result<(), OverMemory> {
        if bytes > self.bytes {
            return Err(OverMemory { what: what.to_string(), bytes, limit: self.describe() });
        }
        Ok(())
    }
}

/// Work whose estimate is above a [`MemoryLimit`]: the one message every front end prints.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} would take about {} of memory, above {limit}; raise --max-memory to try", human_bytes(*.bytes))]
pub struct OverMemory {
    /// What was estimated, e.g. `the simulation (512 × 512 cells, 100 robots)`.
    pub what: String,
    /// The estimate, bytes.
    pub bytes: u64,
    /// The limit, in words ([`MemoryLimit::describe`]).
    pub limit: String,
}

fn status_kb(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    line[key.len()..].split_whitespace().next()?.parse().ok()
}

#[cfg(unix)]
fn rlimit(resource: i32) -> Option<u64> {
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes one `rlimit` through a valid pointer.
    #[allow(unsafe_code)]
    let ok = unsafe { libc::getrlimit(resource as _, &mut limit) } == 0;
    // `rlim_t` is `u64` here but not on every Unix.
    #[allow(clippy::unnecessary_cast)]
    let current = limit.rlim_cur as u64;
    (ok && limit.rlim_cur != libc::RLIM_INFINITY).then_some(current)
}

/// The memory limits of the cgroups named in `proc_self_cgroup` (the text of /proc/self/cgroup),
/// under the cgroup file system mounted at `root`: v2 `memory.max` less `memory.current`, v1
/// `memory.limit_in_bytes` less `memory.usage_in_bytes`, of the process's cgroup and each parent.
pub fn cgroup_limits(proc_self_cgroup: &str, root: &Path) -> Vec<Limit> {
    let mut found = Vec::new();
    for line in proc_self_cgroup.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(_), Some(controllers), Some(path)) = (parts.next(), parts.next(), parts.next()) else { continue };
        let rel = path.trim_start_matches('/');
        let (base, max_file, used_file) = if controllers.is_empty() {
            (root.to_path_buf(), "memory.max", "memory.current")
        } else if controllers.split(',').any(|c| c == "memory") {
            (root.join("memory"), "memory.limit_in_bytes", "memory.usage_in_bytes")
        } else {
            continue;
        };
        let mut dir: PathBuf = base.join(rel);
        loop {
            if let Some(max) = read_number(&dir.join(max_file)) {
                // v1 writes "no limit" as a huge number.
                if max < 1 << 60 {
                    let used = read_number(&dir.join(used_file)).unwrap_or(0);
                    found.push(Limit {
                        free: max.saturating_sub(used),
                        what: format!(
                            "the memory limit of cgroup {} ({max_file}) of {}",
                            dir.display(),
                            human_bytes(max)
                        ),
                    });
                }
            }
            if dir == base || !dir.pop() || !dir.starts_with(&base) {
                break;
            }
        }
    }
    found
}

fn read_number(path: &Path) -> Option<u64> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tightest_limit_less_a_quarter_is_the_budget() {
        let limits = [
            Limit { free: 8 << 30, what: "a".into() },
            Limit { free: 2 << 30, what: "the address-space limit".into() },
        ];
        let b = budget_of(&limits);
        assert_eq!(b.bytes, (2u64 << 30) * 3 / 4);
        assert!(b.source.starts_with("the address-space limit"), "{}", b.source);
    }

    #[test]
    fn a_memory_limit_names_itself_and_the_estimate() {
        let limit = MemoryLimit::flag(10_000);
        assert_eq!(limit.check("x", 10_000), Ok(()));
        let e = limit.check("the simulation (10 × 10 cells, 1 robots)", 2_000_000).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the simulation (10 × 10 cells, 1 robots) would take about 2 MB of memory, above --max-memory 10 KB; \
             raise --max-memory to try"
        );
        let by_default = MemoryLimit { bytes: 1, from_flag: false }.describe();
        assert!(by_default.starts_with("the budget of 1 bytes from "), "{by_default}");
    }

    #[test]
    fn cgroup_files_are_read_for_v2_and_v1() {
        let root = std::env::temp_dir().join(format!("altruist-cgroup-test-{}", std::process::id()));
        let v2 = root.join("job/step");
        std::fs::create_dir_all(&v2).unwrap();
        std::fs::write(v2.join("memory.max"), "1073741824\n").unwrap();
        std::fs::write(v2.join("memory.current"), "73741824\n").unwrap();
        std::fs::write(root.join("job/memory.max"), "max\n").unwrap();
        let found = cgroup_limits("0::/job/step\n", &root);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].free, 1_000_000_000);
        let v1 = root.join("memory/slurm");
        std::fs::create_dir_all(&v1).unwrap();
        std::fs::write(v1.join("memory.limit_in_bytes"), "500000000\n").unwrap();
        let found = cgroup_limits("4:memory:/slurm\n3:cpu:/other\n", &root);
        assert_eq!(found.iter().map(|l| l.free).collect::<Vec<_>>(), [500_000_000]);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
