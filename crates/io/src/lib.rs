//! Files in and out for altruist, bounded and crash-safe.
//!
//! * Reads ([`read_capped`], [`read_head`]) refuse what is not a regular file (a FIFO would hang,
//!   `/dev/zero` would never end) by its type before reading, and files above a size cap.
//! * Writes ([`write_atomic`], [`TempFile`]) go to a temporary name beside the destination and are
//!   renamed whole; a [`Transaction`] makes the files of one command visible together, under a
//!   journal that [`clean_stale`] finishes if the process was killed during the renames.
//! * [`interrupt`] removes this process's temporaries (on SIGINT and SIGTERM), and [`clean_stale`]
//!   those that dead processes left.
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("altruist-io-doc-{}", std::process::id()));
//! let tx = altruist_io::Transaction::begin()?;
//! altruist_io::write_atomic(&dir.join("runs.csv"), b"run\n0\n")?;
//! altruist_io::write_atomic(&dir.join("summary.json"), b"{}\n")?;
//! assert!(!dir.join("runs.csv").exists()); // nothing until the commit
//! tx.commit()?;
//! assert_eq!(altruist_io::read_capped(&dir.join("runs.csv"), 100)?, b"run\n0\n");
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

pub mod budget;
pub mod digest;
mod read;
mod write;

pub use digest::{Verified, VerifyError, verify_dir};
pub use read::{MAX_MAP_FILE_BYTES, MAX_SCENARIO_FILE_BYTES, read_capped, read_head, regular_file_len};
pub use write::{Cleaned, TempFile, Transaction, WriteError, clean_stale, interrupt, write_atomic};
