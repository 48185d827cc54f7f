//! `altruist sweep … --slurm`: a Slurm job array running the same sweep command, one array task
//! per shard, and the merge as a job that depends on the array.
//!
//! The array task is this very command line (less `--slurm`, `--shards`, `--sbatch`, `--out`,
//! `--threads`, `--json`) with `--shard ${SLURM_ARRAY_TASK_ID}/N`, so the shards have the plan hash
//! of the sweep run here and merge into the same files.

use std::path::{Path, PathBuf};

use crate::plan::InputError;

/// Options dropped from the forwarded command line, with whether they take a value.
const DROPPED: [(&str, bool); 6] = [
    ("--slurm", false),
    ("--json", false),
    ("--shards", true),
    ("--sbatch", true),
    ("--out", true),
    ("--threads", true),
];

/// Single-quoted for the shell.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The arguments after `sweep` of this process, less the dropped options.
fn forwarded() -> Vec<String> {
    let args: Vec<String> = std::env::args().collect();
    let start = args.iter().position(|a| a == "sweep").map_or(args.len(), |i| i + 1);
    let mut out = Vec::new();
    let mut skip_value = false;
    for a in &args[start..] {
        if skip_value {
            skip_value = false;
            continue;
        }
        match DROPPED.iter().find(|(name, _)| a == name || a.starts_with(&format!("{name}="))) {
            Some((name, takes)) => skip_value = *takes && a == name,
            None => out.push(a.clone()),
        }
    }
    out
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    if p.is_absolute() { Ok(p.to_path_buf()) } else { Ok(std::env::current_dir()?.join(p)) }
}

/// Writes `OUT/slurm/{array.sbatch, merge.sbatch, submit.sh}` (and the `logs` folder); returns the
/// files written.
pub fn write_scripts(out: &Path, shards: u64, sbatch: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    for option in sbatch {
        if !option.starts_with('-') || option.contains('\n') {
            return Err(InputError(format!(
                "--sbatch `{option}`: expected an sbatch option such as --partition=short"
            ))
            .into());
        }
    }
    let exe = std::env::current_exe()?;
    let cwd = std::env::current_dir()?;
    let out = absolute(out)?;
    let dir = out.join("slurm");
    let logs = dir.join("logs");
    let shards_dir = out.join("shards");
    let extra: String = sbatch.iter().map(|o| format!("#SBATCH {o}\n")).collect();
    let args: Vec<String> = forwarded().iter().map(|a| quote(a)).collect();
    let array = format!(
        "#!/bin/bash\n\
         # One shard of the sweep per array task; written by `altruist sweep --slurm`.\n\
         #SBATCH --job-name=altruist-sweep\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={log}\n\
         {extra}\
         set -euo pipefail\n\
         cd {cwd}\n\
         exec {exe} sweep {args} --shard \"${{SLURM_ARRAY_TASK_ID}}/{shards}\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" --out {shards_dir}\n",
        last = shards - 1,
        log = logs.join("shard-%a.out").display(),
        cwd = quote(&cwd.to_string_lossy()),
        exe = quote(&exe.to_string_lossy()),
        args = args.join(" "),
        shards_dir = quote(&shards_dir.to_string_lossy()),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Merges the shards once every array task has succeeded.\n\
         #SBATCH --job-name=altruist-sweep-merge\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={log}\n\
         {extra}\
         set -euo pipefail\n\
         exec {exe} sweep merge {shards_dir} --out {out}\n",
        log = logs.join("merge.out").display(),
        exe = quote(&exe.to_string_lossy()),
        shards_dir = quote(&shards_dir.to_string_lossy()),
        out = quote(&out.to_string_lossy()),
    );
    let submit = format!(
        "#!/bin/bash\n\
         # Submits the job array, then the merge to run after it succeeds. Prints both job ids.\n\
         set -euo pipefail\n\
         here={here}\n\
         array=$(sbatch --parsable \"$here/array.sbatch\")\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" \"$here/merge.sbatch\")\n\
         merge=${{merge%%;*}}\n\
         echo \"$array $merge\"\n",
        here = quote(&dir.to_string_lossy()),
    );
    std::fs::create_dir_all(&logs).map_err(|e| InputError(format!("{}: cannot create: {e}", logs.display())))?;
    let mut written = Vec::new();
    for (name, text) in [("array.sbatch", array), ("merge.sbatch", merge), ("submit.sh", submit)] {
        let path = dir.join(name);
        altruist_experiments::write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_survives_quotes_and_spaces() {
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), "'it'\\''s'");
    }
}
