//! Serves the viewer without the `altruist` binary:
//! `cargo run -p altruist-viewer --example serve -- [SCENARIO] [PORT]`.

use altruist_sim::Scenario;
use altruist_viewer::{ServeConfig, bind};

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "extractor".into());
    let port = args.next().map(|p| p.parse()).transpose()?.unwrap_or(8080);
    let scenario = Scenario::builtin(&name).ok_or_else(|| format!("no built-in scenario {name:?}"))?;
    let mut config = ServeConfig::new(scenario);
    config.port = port;
    let server = bind(config).await?;
    println!("altruist viewer at {}", server.url());
    server.run().await?;
    Ok(())
}
