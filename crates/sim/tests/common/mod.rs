//! What the sim's determinism tests share.

use altruist_sim::Frame;

/// Every number of a frame, as bits, in order.
pub fn bits(f: &Frame) -> Vec<u64> {
    let mut out = vec![f.step];
    for r in &f.robots {
        for x in [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.personal, r.energy, r.load] {
            out.push(x.to_bits() as u64);
        }
        for x in [r.signal.intensity, r.signal.variation, r.signal.sign] {
            out.push(x.to_bits() as u64);
        }
        out.push(r.emitting as u64);
        out.push(altruist_sim::activity_index(r.activity) as u64);
    }
    for m in &f.mines {
        out.push(m.volume.to_bits() as u64);
    }
    let m = &f.metrics;
    for x in [m.delivered, m.extracted, m.carried, m.mine_volume_left, m.mean_personal, m.mean_interactive] {
        out.push(x.to_bits());
    }
    out.extend(m.activities.iter().map(|&a| a as u64));
    out.extend([m.emitting as u64, m.at_mines as u64, m.exhausted as u64, m.overlaps]);
    out
}
