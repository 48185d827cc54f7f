//! `altruist web DIR`: the viewer as a static site (the page, its worker and the simulator's
//! `.wasm`) that any static file host serves, with no `altruist serve` behind it.

use std::path::PathBuf;

use crate::args::WebArgs;
use crate::plan::InputError;

/// Where `scripts/build-web.sh` leaves the module, in this checkout.
const BUILT_WASM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/target/web/altruist_web.wasm");

/// The module to ship: `--wasm`, else `ALTRUIST_WEB_WASM`, else the one built in this checkout.
fn wasm_path(args: &WebArgs) -> PathBuf {
    args.wasm
        .clone()
        .or_else(|| std::env::var_os("ALTRUIST_WEB_WASM").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(BUILT_WASM))
}

/// Writes the site into `args.dir` and lists what it wrote.
pub fn execute(args: &WebArgs) -> anyhow::Result<()> {
    let wasm_file = wasm_path(args);
    let wasm = std::fs::read(&wasm_file).map_err(|e| {
        InputError(format!(
            "{}: cannot read the simulator's module: {e}; build it first with `bash scripts/build-web.sh` \
             (in the source tree), or pass --wasm FILE",
            wasm_file.display()
        ))
    })?;
    let files = altruist_web::site::site_files(&wasm, &wasm_file.display().to_string())
        .map_err(|e| InputError(e.to_string()))?;
    for (name, bytes) in &files {
        crate::run::write_whole(&args.dir.join(name), bytes)?;
    }
    println!("wrote the viewer without a server into {}: {} files", args.dir.display(), files.len());
    println!("  serve it with any static file server, e.g. `python3 -m http.server -d {}`", args.dir.display());
    Ok(())
}
