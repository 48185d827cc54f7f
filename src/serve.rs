//! `altruist serve`: the browser viewer on a local address.

use crate::args::ServeArgs;
use crate::plan::{InputError, load_scenario};

/// Checks the arguments, binds, prints the address, and serves until Ctrl-C.
pub fn execute(args: &ServeArgs, limits: &crate::limits::Limits) -> anyhow::Result<()> {
    if let Some(endpoint) = &args.zenoh {
        return live(args, endpoint, limits);
    }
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
    let runtime = server_runtime()?;
    runtime.block_on(async {
        let server = altruist_viewer::bind(config).await.map_err(|e| InputError(e.to_string()))?;
        warn_if_exposed(&args.host);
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

/// `altruist serve --zenoh ENDPOINT`: the live table of a run of robots as processes, fed by
/// `altruist-swarm`'s watcher, on the viewer's live page and `/live.json`.
fn live(args: &ServeArgs, endpoint: &str, limits: &crate::limits::Limits) -> anyhow::Result<()> {
    use altruist_swarm::watch::{Snapshot, Watcher};
    use altruist_viewer::live::{LiveConfig, LiveRobot, LiveTable, bind_live};

    if !altruist_swarm::keys::Keys::valid_swarm(&args.swarm) {
        return Err(InputError(format!(
            "--swarm {}: a swarm name is one key chunk, without '/', '*', '$', '?' or '#'",
            args.swarm
        ))
        .into());
    }
    let endpoints = vec![endpoint.to_string()];
    // The endpoint's form is input; failing to reach it is not.
    altruist_swarm::net::config(altruist_swarm::net::Role::Robot, &endpoints, std::time::Duration::ZERO)
        .map_err(|e| InputError(format!("--zenoh: {e}")))?;
    // The scenario gives the plot its world (the page fits the robots without one).
    let (scenario, raster) = load_scenario(&args.scenario, limits)?;
    let world = match raster {
        Some(r) => Some(r.world_size()),
        None => altruist_sim::builtin_raster(&scenario.world.map).ok().flatten().map(|r| r.world_size()),
    };
    let wait = std::time::Duration::from_secs(args.wait);
    let watcher = Watcher::open(&endpoints, &args.swarm, wait).map_err(|e| {
        anyhow::anyhow!("cannot watch swarm `{}` at {endpoint} (tried for {}s): {e}", args.swarm, args.wait)
    })?;
    let source_name = format!("{} @ {endpoint}", args.swarm);
    let table = move |s: Snapshot| LiveTable {
        source: source_name.clone(),
        world: world.map(|w| [w.x, w.y]),
        newest_step: s.newest_step,
        signals: s.signals,
        malformed: s.malformed,
        robots: s
            .robots
            .into_iter()
            .map(|r| LiveRobot {
                robot_id: r.robot_id,
                step: r.step,
                cell: r.cell,
                x: r.x,
                y: r.y,
                intensity: r.intensity,
                variation: r.variation,
                sign: r.sign,
                emitting: r.emitting,
                age_steps: r.age_steps,
                age_seconds: r.age_seconds,
            })
            .collect(),
    };
    let source = std::sync::Arc::new(move || table(watcher.snapshot()));
    let mut config = LiveConfig::default();
    config.host = args.host.clone();
    config.port = args.port;
    config.token = args.token.clone();
    config.allowed_hosts = args.allow_host.clone();
    let runtime = server_runtime()?;
    runtime.block_on(async {
        let server = bind_live(config, source).await.map_err(|e| InputError(e.to_string()))?;
        warn_if_exposed(&args.host);
        let url = server.url();
        println!("altruist live viewer of swarm `{}` at {url} (Ctrl-C to stop)", args.swarm);
        if args.open {
            open_browser(&url);
        }
        server.run().await.map_err(anyhow::Error::from)
    })
}

/// The runtime both servers run on.
fn server_runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start the server runtime: {e}"))
}

/// Says so on stderr when `host` is reachable from other machines.
fn warn_if_exposed(host: &str) {
    if !altruist_viewer::is_loopback(host) {
        eprintln!("warning: serving on {host} — reachable from other machines");
    }
}
