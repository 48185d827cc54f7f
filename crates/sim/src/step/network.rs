//! Signals over a lossy, late network ([`NetworkParams`]): what each robot published, kept for
//! `delay` steps by robot id, and a seeded verdict per message. Only a scenario whose network is
//! not ideal builds one; the paper's network (the default) senses the published broadcast as it is.

use glam::Vec2;

use crate::scenario::network::NetworkParams;
use crate::seeding::mix;
use crate::space::ids::RobotId;
use crate::space::robots::Broadcast;

/// What one robot published at one step: where it was and what it broadcast.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Published {
    pub position: Vec2,
    pub broadcast: Broadcast,
}

/// The published states of the last `delay + 1` steps, by robot id, and how far the robots moved
/// between them.
#[derive(Clone, Debug)]
pub(crate) struct SignalNetwork {
    params: NetworkParams,
    /// Seeds the loss verdicts: a stream of the run's seed of its own.
    loss_seed: u64,
    /// Lost when the hash is below this (`loss · 2⁶⁴`); every message when `loss = 1`.
    loss_below: u64,
    robots: usize,
    /// `delay + 1` rows of `robots` entries: row `k mod (delay + 1)` holds publication `k`.
    history: Vec<Published>,
    /// The largest move of any robot into publication `k` (row as `history`).
    largest_move: Vec<f32>,
    /// Publications recorded: `0..recorded`.
    recorded: u64,
}

/// The tag of the loss verdicts' stream (`mix(seed ^ tag)`).
const LOSS_STREAM: u64 = 0x4E45_5457_4F52_4B21;

impl SignalNetwork {
    /// The network of a run seeded `seed`, for `robots` robots; `None` for the ideal one.
    pub fn new(params: NetworkParams, seed: u64, robots: usize) -> Option<SignalNetwork> {
        if params.is_ideal() {
            return None;
        }
        let rows = params.delay as usize + 1;
        let loss_below = if params.loss >= 1.0 { u64::MAX } else { (params.loss as f64 * 2f64.powi(64)) as u64 };
        Some(SignalNetwork {
            params,
            loss_seed: mix(seed ^ LOSS_STREAM),
            loss_below,
            robots,
            history: if params.delay > 0 { vec![Published::default(); rows * robots] } else { Vec::new() },
            largest_move: vec![0.0; rows],
            recorded: 0,
        })
    }

    /// The steps a signal takes to arrive.
    pub fn delay(&self) -> u64 {
        self.params.delay as u64
    }

    /// Bytes per robot of the kept publications.
    pub fn bytes_per_robot(&self) -> usize {
        if self.params.delay > 0 { (self.params.delay as usize + 1) * size_of::<Published>() } else { 0 }
    }

    /// Records publication `k`, what robots sense at step `k` (positions and broadcast in slot
    /// order, with their ids), once per step before sensing. Steps are recorded in order; a
    /// publication already recorded is left alone.
    pub fn record(&mut self, k: u64, positions: &[Vec2], ids: &[RobotId], broadcast: &[Broadcast]) {
        if self.params.delay == 0 || k < self.recorded {
            return;
        }
        let rows = self.params.delay as u64 + 1;
        let row = (k % rows) as usize * self.robots;
        let previous = k.checked_sub(1).filter(|&p| p + 1 == self.recorded).map(|p| (p % rows) as usize * self.robots);
        let mut largest = 0.0f32;
        for ((&position, robot_id), &b) in positions.iter().zip(ids).zip(broadcast) {
            let id = robot_id.index();
            if let Some(prev) = previous {
                largest = largest.max(position.distance(self.history[prev + id].position));
            }
            self.history[row + id] = Published { position, broadcast: b };
        }
        // A gap in the record (it cannot happen in a step loop) would hide moves: no bound then.
        self.largest_move[(k % rows) as usize] = if previous.is_some() || k == 0 { largest } else { f32::INFINITY };
        self.recorded = k + 1;
    }

    /// What arrives at step `k`: publication `k − delay` by robot id (empty without a delay), and how far any robot may
    /// have moved since (so a query around the current positions widened by it finds every
    /// emitter that was in range then); `None` in the first `delay` steps, when nothing has
    /// arrived yet.
    pub fn arriving(&self, k: u64) -> Option<(&[Published], f32)> {
        let d = self.delay();
        if d == 0 {
            // Nothing is kept: what arrives is the broadcast being sensed.
            return Some((&[], 0.0));
        }
        let sent = k.checked_sub(d)?;
        if k >= self.recorded {
            return None;
        }
        let rows = d + 1;
        let row = (sent % rows) as usize * self.robots;
        let moved: f32 = (sent + 1..=k).map(|m| self.largest_move[(m % rows) as usize]).sum();
        Some((&self.history[row..row + self.robots], moved))
    }

    /// Whether the message robot `emitter` sent at step `sent` is lost on its way to `receiver`:
    /// a hash of the run, the step and the pair, the same on any thread and in any order.
    #[inline]
    pub fn lost(&self, sent: u64, receiver: u32, emitter: u32) -> bool {
        if self.loss_below == 0 {
            return false;
        }
        if self.loss_below == u64::MAX {
            return true;
        }
        let pair = (receiver as u64) << 32 | emitter as u64;
        mix(self.loss_seed ^ mix(sent ^ mix(pair))) < self.loss_below
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use altruist_model::Signal;

    fn published(intensity: f32) -> Broadcast {
        Broadcast { signal: Signal { intensity, ..Signal::default() }, emitting: true }
    }

    #[test]
    fn the_ideal_network_builds_nothing() {
        assert!(SignalNetwork::new(NetworkParams::default(), 1, 10).is_none());
    }

    #[test]
    fn a_delayed_robot_hears_the_publication_of_delay_steps_ago() {
        let mut net = SignalNetwork::new(NetworkParams { loss: 0.0, delay: 2 }, 1, 2).expect("not ideal");
        let ids = [RobotId(1), RobotId(0)];
        for k in 0..5u64 {
            let x = k as f32;
            // Robot 1 moves 1 a step, robot 0 moves 0.5 a step; slots in reverse id order.
            let positions = [Vec2::new(x, 0.0), Vec2::new(0.5 * x, 1.0)];
            net.record(k, &positions, &ids, &[published(0.1 * x), published(-0.1 * x)]);
            let arriving = net.arriving(k);
            if k < 2 {
                assert!(arriving.is_none(), "step {k}: nothing sent yet");
                continue;
            }
            let (by_id, moved) = arriving.expect("sent");
            let sent = (k - 2) as f32;
            assert_eq!(by_id[1].position, Vec2::new(sent, 0.0));
            assert_eq!(by_id[0].position, Vec2::new(0.5 * sent, 1.0));
            assert_eq!(by_id[1].broadcast.signal.intensity, 0.1 * sent);
            // Two steps of at most 1 each.
            assert_eq!(moved, 2.0);
        }
    }

    #[test]
    fn the_share_of_lost_messages_is_the_loss() {
        for loss in [0.0f32, 0.1, 0.25, 0.5, 1.0] {
            // With loss 0 the network must still be built to be asked: a delay makes it real.
            let net = SignalNetwork::new(NetworkParams { loss, delay: 1 }, 7, 100).expect("not ideal");
            let mut lost = 0u32;
            let total = 200u32 * 100;
            for sent in 0..200u64 {
                for receiver in 0..10u32 {
                    for emitter in 0..10u32 {
                        lost += net.lost(sent, receiver, emitter) as u32;
                    }
                }
            }
            let share = lost as f64 / total as f64;
            assert!((share - loss as f64).abs() < 0.01, "loss {loss}: {share}");
            // A pure function of the run, the step and the pair.
            assert_eq!(net.lost(3, 4, 5), net.lost(3, 4, 5));
        }
    }

    #[test]
    fn loss_verdicts_differ_between_directions_and_seeds() {
        let a = SignalNetwork::new(NetworkParams { loss: 0.5, delay: 0 }, 1, 10).expect("not ideal");
        let b = SignalNetwork::new(NetworkParams { loss: 0.5, delay: 0 }, 2, 10).expect("not ideal");
        let verdicts = |n: &SignalNetwork, flip: bool| -> Vec<bool> {
            (0..64u64).map(|s| if flip { n.lost(s, 2, 1) } else { n.lost(s, 1, 2) }).collect()
        };
        assert_ne!(verdicts(&a, false), verdicts(&a, true));
        assert_ne!(verdicts(&a, false), verdicts(&b, false));
    }
}
