//! The bench against the server's protocol and the native simulation: the same messages, the
//! same frames to the byte, for every built-in scenario and a scenario loaded from TOML.

use altruist_sim::{Scenario, Simulation};
use altruist_web::protocol::{FrameHeader, encode_frame};
use altruist_web::site::{VIEWER_ASSETS, WASM_FILE, WEB_ASSETS, site_files};
use altruist_web::{Bench, Caps, Outgoing};
use serde_json::Value;

/// Every message queued so far: JSON values and binary messages, in order.
fn drain(bench: &mut Bench) -> (Vec<Value>, Vec<Vec<u8>>) {
    let (mut texts, mut binaries) = (Vec::new(), Vec::new());
    while let Some(m) = bench.next_message() {
        match m {
            Outgoing::Text(t) => texts.push(serde_json::from_str(&t).expect("JSON")),
            Outgoing::Binary(b) => binaries.push(b),
        }
    }
    (texts, binaries)
}

fn frames(binaries: &[Vec<u8>]) -> Vec<&Vec<u8>> {
    binaries.iter().filter(|b| b.starts_with(b"ALTF")).collect()
}

#[test]
fn it_greets_like_the_server() {
    let mut bench = Bench::new(Scenario::builtin("extractor").unwrap(), Caps::one_page(), 0.0).unwrap();
    let (texts, binaries) = drain(&mut bench);
    let server_hello: Value = serde_json::from_str(
        &altruist_viewer::protocol::ServerMessage::hello(&altruist_viewer::Caps::default()).to_json(),
    )
    .unwrap();
    let mut hello = texts[0].clone();
    // One simulation: the page's own.
    assert_eq!(hello["caps"]["max_simulations"], 1);
    hello["caps"]["max_simulations"] = server_hello["caps"]["max_simulations"].clone();
    assert_eq!(hello, server_hello);
    assert_eq!(texts[1]["type"], "state");
    assert_eq!(texts[1]["scenario"], "extractor");
    assert_eq!(texts[1]["playing"], true);
    assert!(binaries[0].starts_with(b"ALTR"), "the map comes first");
    let f = FrameHeader::decode(frames(&binaries)[0]).expect("a frame");
    assert_eq!((f.epoch, f.step, f.robots), (1, 0, 50));
}

/// The bench's frames against a native run with the server's encoder, for every built-in.
#[test]
fn every_builtin_steps_as_the_native_simulation_to_the_byte() {
    for name in Scenario::builtin_names() {
        let mut scenario = Scenario::builtin(name).unwrap();
        if *name == "extractor-large" {
            scenario.set_robot_count(400);
        }
        let mut bench = Bench::new(scenario.clone(), Caps::one_page(), 0.0).unwrap();
        drain(&mut bench);
        bench.command(r#"{"cmd":"step","count":120}"#, 1.0);
        let (texts, binaries) = drain(&mut bench);
        assert_eq!(texts.len(), 1, "{name}: one state");
        assert_eq!(texts[0]["step"], 120, "{name}");
        assert_eq!(texts[0]["playing"], false, "{name}");
        // The native run on threads where it can: the bench has none, and the results are the same.
        let mut native = Simulation::new(&scenario).unwrap();
        native.set_parallel(true);
        native.run(120, &mut ());
        let frame = frames(&binaries);
        assert_eq!(frame.len(), 1, "{name}: one frame");
        assert_eq!(frame[0], &encode_frame(&native.frame(), 1, false), "{name}: the frames differ");
        assert_eq!(
            frame[0],
            &altruist_viewer::protocol::encode_frame(&native.frame(), 1, false),
            "{name}: not the server's encoding"
        );
    }
}

#[test]
fn a_scenario_loaded_from_toml_resets_the_world() {
    let mut bench = Bench::new(Scenario::builtin("extractor").unwrap(), Caps::one_page(), 0.0).unwrap();
    drain(&mut bench);
    let mut corridor = Scenario::builtin("corridor").unwrap();
    corridor.name = "my-corridor".into();
    corridor.robots.count = 12;
    let command = serde_json::json!({ "cmd": "load_scenario", "toml": corridor.to_toml_string() }).to_string();
    bench.command(r#"{"cmd":"pause"}"#, 1.0);
    bench.command(&command, 2.0);
    let (texts, binaries) = drain(&mut bench);
    let state = texts.last().unwrap();
    assert_eq!(state["scenario"], "my-corridor");
    assert_eq!(state["robots"], 12);
    assert_eq!(state["epoch"], 2);
    assert_eq!(state["note"]["applied"], "reset-done");
    assert!(binaries.iter().any(|b| b.starts_with(b"ALTR")), "the new map is sent");
    let f = FrameHeader::decode(frames(&binaries).last().unwrap()).unwrap();
    assert_eq!((f.epoch, f.step, f.robots), (2, 0, 12));

    bench.command(r#"{"cmd":"load_scenario","toml":"robots = 3"}"#, 3.0);
    bench.command(r#"{"cmd":"load_scenario","toml":"[world.map]\nkind = \"file\"\nfile = \"x.yaml\""}"#, 3.0);
    let (texts, _) = drain(&mut bench);
    let errors: Vec<_> = texts.iter().filter(|t| t["type"] == "error").collect();
    assert_eq!(errors.len(), 2, "{texts:?}");
    assert!(errors.iter().all(|e| e["code"] == "scenario"), "{errors:?}");
    assert_eq!(texts.last().unwrap()["scenario"], "my-corridor", "the old world goes on");
}

#[test]
fn bad_commands_get_errors_and_the_run_goes_on() {
    let mut bench = Bench::new(Scenario::builtin("corridor").unwrap(), Caps::one_page(), 0.0).unwrap();
    drain(&mut bench);
    for (bad, code) in [
        ("not json", "malformed"),
        (r#"{"cmd":"fly"}"#, "malformed"),
        (r#"{"cmd":"set","alpha":2}"#, "out_of_range"),
        (r#"{"cmd":"scenario","name":"nowhere"}"#, "out_of_range"),
        (r#"{"cmd":"inspect","robot":1000}"#, "out_of_range"),
    ] {
        bench.command(bad, 1.0);
        let (texts, _) = drain(&mut bench);
        let error = texts.iter().find(|t| t["type"] == "error").unwrap_or_else(|| panic!("{bad}: no error"));
        assert_eq!(error["code"], code, "{bad}");
    }
    let long = format!(r#"{{"cmd":"load_scenario","toml":"{}"}}"#, "x".repeat(70_000));
    bench.command(&long, 1.0);
    assert_eq!(drain(&mut bench).0[0]["code"], "too_large");
}

#[test]
fn it_plays_at_the_rate_and_waits_for_acknowledgements() {
    let mut bench = Bench::new(Scenario::builtin("corridor").unwrap(), Caps::one_page(), 0.0).unwrap();
    drain(&mut bench);
    bench.command(r#"{"cmd":"speed","steps_per_second":100}"#, 0.0);
    drain(&mut bench);
    // 100 steps per second: a step every 10 ms of the host's clock.
    let mut now = 0.0;
    while now < 1000.0 {
        bench.tick(now, || now);
        now += bench.wait_ms(now).expect("playing").max(0.5);
    }
    assert!((99..=101).contains(&bench.step_count()), "{} steps in one second", bench.step_count());
    // One frame was sent at start; one more credit is left, then none until an acknowledgement.
    let (_, binaries) = drain(&mut bench);
    assert_eq!(frames(&binaries).len(), 1);
    bench.tick(now + 20.0, || now + 20.0);
    assert!(drain(&mut bench).1.is_empty(), "no frame without an acknowledgement");
    bench.command(r#"{"cmd":"ack"}"#, now + 21.0);
    let (_, binaries) = drain(&mut bench);
    let f = FrameHeader::decode(frames(&binaries)[0]).unwrap();
    assert_eq!(f.step, bench.step_count(), "the latest frame, not a queued one");
    bench.command(r#"{"cmd":"pause"}"#, now + 22.0);
    drain(&mut bench);
    assert_eq!(bench.wait_ms(now + 22.0), None, "paused: nothing to do until a command");
}

#[test]
fn the_site_holds_every_page_asset_and_the_module() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../protocol/assets");
    let mut on_disk: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    on_disk.sort();
    let mut listed: Vec<String> = VIEWER_ASSETS.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(listed, on_disk, "every asset of the viewer's page must be in the static site");

    let files = site_files(b"\0asm\x01\0\0\0", "test.wasm").unwrap();
    assert_eq!(files.len(), VIEWER_ASSETS.len() + WEB_ASSETS.len() + 1);
    let index = String::from_utf8(files.iter().find(|(n, _)| *n == "index.html").unwrap().1.clone()).unwrap();
    let transport = index.find("<script src=\"altruist-web.js\">").expect("the transport is loaded");
    let page = index.find("<script src=\"viewer.js\"").expect("the page's script, relative");
    assert!(transport < page, "the transport loads first");
    assert!(!index.contains("href=\"/") && !index.contains("src=\"/"), "no root-relative paths");
    assert!(files.iter().any(|(n, b)| *n == WASM_FILE && b.starts_with(b"\0asm")));
    assert!(site_files(b"<html>", "page.html").unwrap_err().to_string().contains("page.html"));
}
