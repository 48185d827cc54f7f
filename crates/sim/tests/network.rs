//! A lossy, late network (`[network]`): the network path senses what the ideal one does when
//! nothing is lost or late, loses every signal at loss 1, delivers nothing in the first `delay`
//! steps, and stays deterministic whatever the threads.

use altruist_sim::step::remote::RemoteError;
use altruist_sim::{PhysicsKind, Scenario, Simulation};

mod common;
use common::bits;

/// Every number of a frame and the architecture's totals, as bits.
fn with_totals(sim: &Simulation) -> Vec<u64> {
    let mut out = bits(&sim.frame());
    let w = sim.swarm_metrics();
    out.extend([w.mean_interactive.to_bits(), w.emitting as u64, w.altruists as u64]);
    out
}

fn trace(scenario: &Scenario, steps: u64, parallel: bool, lanes: bool) -> Vec<Vec<u64>> {
    let mut sim = Simulation::new(scenario).unwrap();
    sim.set_parallel(parallel);
    sim.set_sensing_in_lanes(lanes);
    (0..steps)
        .map(|_| {
            sim.step(&mut ());
            with_totals(&sim)
        })
        .collect()
}

/// The most altruists at once over a run, and at which step robots first became altruists.
fn altruists(scenario: &Scenario, steps: u64) -> (u32, Option<u64>) {
    let mut sim = Simulation::new(scenario).unwrap();
    let (mut most, mut first) = (0, None);
    for _ in 0..steps {
        sim.step(&mut ());
        let a = sim.swarm_metrics().altruists;
        most = most.max(a);
        if a > 0 && first.is_none() {
            first = Some(sim.swarm_metrics().step);
        }
    }
    (most, first)
}

fn extractor(physics: PhysicsKind) -> Scenario {
    let mut s = Scenario::builtin("extractor").unwrap();
    s.world.physics = physics;
    s
}

#[test]
fn a_network_that_loses_nothing_senses_as_the_ideal_one_to_the_bit() {
    // loss 1e-30 rounds to no lost message, but builds the network and senses through it.
    for physics in [PhysicsKind::Continuous, PhysicsKind::Pixel] {
        let ideal = extractor(physics);
        let mut nearly = ideal.clone();
        nearly.network.loss = 1e-30;
        let want = trace(&ideal, 400, false, true);
        assert_eq!(trace(&nearly, 400, false, true), want, "{physics:?}");
        // The ideal run must recruit, or the comparison says little.
        assert!(want.iter().any(|b| b[b.len() - 1] > 0), "{physics:?}: no altruist in the ideal run");
    }
}

#[test]
fn every_signal_lost_means_no_robot_follows_a_call() {
    let ideal = extractor(PhysicsKind::Continuous);
    assert!(altruists(&ideal, 600).0 > 0, "the ideal run recruits");
    let mut deaf = ideal.clone();
    deaf.network.loss = 1.0;
    assert_eq!(altruists(&deaf, 600).0, 0);
}

#[test]
fn half_the_signals_lost_recruits_fewer_than_none_lost() {
    let ideal = extractor(PhysicsKind::Continuous);
    let mut lossy = ideal.clone();
    lossy.network.loss = 0.5;
    let sum = |s: &Scenario| -> u64 {
        let mut sim = Simulation::new(s).unwrap();
        (0..1500)
            .map(|_| {
                sim.step(&mut ());
                sim.swarm_metrics().altruists as u64
            })
            .sum()
    };
    let (all, half) = (sum(&ideal), sum(&lossy));
    assert!(half > 0 && half < all, "altruist-steps: {half} at loss 0.5, {all} at loss 0");
}

#[test]
fn nothing_arrives_in_the_first_delay_steps() {
    // A robot hears nothing until the first messages have travelled `delay` steps, so none can
    // follow a call before; and the delay changes the run.
    let ideal = extractor(PhysicsKind::Continuous);
    for delay in [1u32, 5, 16] {
        let mut late = ideal.clone();
        late.network.delay = delay;
        let (most, first) = altruists(&late, 600);
        assert!(most > 0, "delay {delay}: no recruitment at all");
        let first = first.expect("recruits");
        assert!(first > delay as u64, "delay {delay}: an altruist at step {first}");
        assert_ne!(trace(&late, 50, false, true), trace(&ideal, 50, false, true), "delay {delay} changes the run");
    }
}

#[test]
fn a_lossy_late_network_is_deterministic_whatever_the_threads_and_lanes() {
    for physics in [PhysicsKind::Continuous, PhysicsKind::Pixel] {
        let mut s = extractor(physics);
        s.network.loss = 0.3;
        s.network.delay = 3;
        let serial = trace(&s, 300, false, true);
        assert_eq!(serial, trace(&s, 300, false, true), "{physics:?}: twice");
        assert_eq!(serial, trace(&s, 300, true, true), "{physics:?}: serial = parallel");
        assert_eq!(serial, trace(&s, 300, false, false), "{physics:?}: lanes = scalar");
    }
}

#[test]
fn network_keys_read_from_toml_and_out_of_range_are_refused() {
    let base = toml::to_string(&Scenario::builtin("extractor").unwrap()).unwrap();
    // The ideal network is left out of a written scenario (recorded runs are unchanged).
    assert!(!base.contains("[network]"));
    let lossy = format!("{base}\n[network]\nloss = 0.25\ndelay = 2\n");
    let s = Scenario::from_toml_str(&lossy).unwrap();
    assert_eq!((s.network.loss, s.network.delay), (0.25, 2));
    assert!(toml::to_string(&s).unwrap().contains("[network]"));
    for bad in ["loss = 1.5", "loss = -0.1", "delay = 17"] {
        let text = format!("{base}\n[network]\n{bad}\n");
        let err = match Scenario::from_toml_str(&text) {
            Ok(s) => s.validate().err().map(|e| e.to_string()).unwrap_or_default(),
            Err(e) => e.to_string(),
        };
        assert!(err.contains("network."), "{bad}: {err}");
    }
}

#[test]
fn robots_as_processes_refuse_a_simulated_network() {
    let mut s = extractor(PhysicsKind::Continuous);
    s.network.loss = 0.1;
    let mut sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.begin_remote_step().err(), Some(RemoteError::SimulatedNetwork));
}
