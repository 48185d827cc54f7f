//! `altruist completions SHELL` and `altruist man`: generated from the same clap definition as
//! `--help`, so they cannot drift from it.

use std::io::Write as _;
use std::path::Path;

use clap::CommandFactory;

use crate::args::Cli;

/// Prints the completion script of `shell` on stdout.
pub fn completions(shell: clap_complete::Shell) -> anyhow::Result<()> {
    let mut command = Cli::command();
    let mut text = Vec::new();
    clap_complete::generate(shell, &mut command, "altruist", &mut text);
    std::io::stdout().write_all(&text)?;
    Ok(())
}

/// The manual: `altruist.1` on stdout, or with `dir` one page per command written there
/// (`altruist.1`, `altruist-run.1`, …).
pub fn man_pages(dir: Option<&Path>) -> anyhow::Result<()> {
    match dir {
        None => {
            let mut page = Vec::new();
            clap_mangen::Man::new(Cli::command()).render(&mut page)?;
            std::io::stdout().write_all(&page)?;
        }
        Some(dir) => {
            crate::outputs::check("man", dir, crate::outputs::Kind::Folder)?;
            std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", dir.display()))?;
            clap_mangen::generate_to(Cli::command(), dir)
                .map_err(|e| anyhow::anyhow!("{}: cannot write the pages: {e}", dir.display()))?;
        }
    }
    Ok(())
}
