//! `altruist serve`: the browser viewer on a local address.

use crate::args::ServeArgs;
use crate::plan::{InputError, load_scenario};

/// Checks the arguments, binds, prints the address, and serves until Ctrl-C.
pub fn execute(args: &ServeArgs, limits: &crate::limits::Limits) -> anyhow::Result<()> {
    let (mut scenario, raster) = load_scenario(&args.scenario, limits)?;
    if let Some(robot_type) = args.robot_type {
        scenario = crate::plan::apply_set(&scenario, &robot_type.assignment())?;
    }
    if scenario.robots.robot_type.is_some_and(altruist_sim::RobotKind::is_orca) {
        return Err(InputError(
            "--robot-type orca: the viewer runs the paper's four types (random, sliding, altruism-goal, \
             repulsion); run ORCA robots with `altruist run --robot-type orca`"
                .into(),
        )
        .into());
    }
    let mut config = altruist_viewer::ServeConfig::new(scenario);
    if let Some(raster) = raster {
        config = config.with_raster(raster);
    }
    // The command line's memory limit, checked by the viewer before every simulation it builds.
    config.caps.max_memory = limits.memory();
    config.host = args.host.clone();
    config.port = args.port;
    config.token = args.token.clone();
    config.allowed_hosts = args.allow_host.clone();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start the server runtime: {e}"))?;
    runtime.block_on(async {
        let server = altruist_viewer::bind(config).await.map_err(|e| InputError(e.to_string()))?;
        if !altruist_viewer::is_loopback(&args.host) {
            eprintln!("warning: serving on {} — reachable from other machines", args.host);
        }
        let url = server.url();
        println!("altruist viewer at {url} (Ctrl-C to stop)");
        if args.open {
            open_browser(&url);
        }
        server.run().await.map_err(anyhow::Error::from)
    })
}

/// Best effort: the desktop's default browser, on any platform (`webbrowser` knows each one's way).
fn open_browser(url: &str) {
    if let Err(e) = webbrowser::open(url) {
        eprintln!("warning: could not open a browser ({e}); visit {url}");
    }
}
