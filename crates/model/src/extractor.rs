//! The extractor robots of §4.1 (Fig. 4): their primitive behaviours and the rule that gives their
//! interactive satisfaction.
//!
//! Fig. 4 is not in the text; the behaviours follow `READING.md`: explore (a correlated random
//! walk), move-to-mine, load-container, return-to-base, unload, and two survival functions with
//! priority, recharge and move-to-base.

use glam::Vec2;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::params::{ParamError, check_range};
use crate::satisfaction::Interaction;
use crate::selection::{Activity, Candidate, TaskId};
use crate::task::{PersonalRule, TaskInfo, TaskSet};

/// The extractor robots' primitive behaviours; the discriminant is the [`TaskId`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[repr(u8)]
pub enum ExtractorTask {
    /// Survival: at the base with energy below the maximum.
    Recharge = 0,
    /// Survival: energy below what the way back needs, with a margin.
    MoveToBase = 1,
    /// A correlated random walk.
    Explore = 2,
    /// A usable mine is perceived.
    MoveToMine = 3,
    /// At a mine that is not empty, the container not full.
    LoadContainer = 4,
    /// Loaded, and the container is full or the mine is left behind.
    ReturnToBase = 5,
    /// At the base with a load.
    Unload = 6,
}

impl ExtractorTask {
    /// Every task, in [`TaskId`] order.
    pub const ALL: [ExtractorTask; 7] = [
        ExtractorTask::Recharge,
        ExtractorTask::MoveToBase,
        ExtractorTask::Explore,
        ExtractorTask::MoveToMine,
        ExtractorTask::LoadContainer,
        ExtractorTask::ReturnToBase,
        ExtractorTask::Unload,
    ];

    /// Its id in the task set.
    pub fn id(self) -> TaskId {
        self as TaskId
    }

    /// The task of an id, if any.
    pub fn from_id(id: TaskId) -> Option<ExtractorTask> {
        Self::ALL.get(id as usize).copied()
    }
}

pub(crate) const INFO: [TaskInfo; 7] = [
    TaskInfo { name: "recharge", survival: true, motion: false, personal: PersonalRule::Static },
    TaskInfo { name: "move-to-base", survival: true, motion: true, personal: PersonalRule::Progress },
    TaskInfo { name: "explore", survival: false, motion: true, personal: PersonalRule::Relaxation },
    TaskInfo { name: "move-to-mine", survival: false, motion: true, personal: PersonalRule::Progress },
    TaskInfo { name: "load-container", survival: false, motion: false, personal: PersonalRule::Extraction },
    TaskInfo { name: "return-to-base", survival: false, motion: true, personal: PersonalRule::Progress },
    TaskInfo { name: "unload", survival: false, motion: false, personal: PersonalRule::Static },
];

/// The intensities and thresholds of the extractor behaviours (Fig. 4; not given by the paper).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExtractorParams {
    /// `Int(explore)`, a constant. (default: 0.3)
    pub explore_intensity: f32,
    /// `Int(move-to-mine)` at the edge of perception; it grows linearly to 1 at the mine. (default: 0.6)
    pub mine_intensity_far: f32,
    /// `Int(return-to-base)` with an empty container; it grows linearly to 1 when full. (default: 0.5)
    pub return_intensity_empty: f32,
    /// Move-to-base triggers when the energy falls below `margin ×` the energy the way back needs.
    /// (default: 1.5)
    pub energy_margin: f32,
    /// At the base, recharge starts below this fraction of `E_max` (and, once started, goes on to
    /// `E_max`). (default: 0.9)
    pub recharge_below: f32,
    /// Standard deviation of the explore heading's turn per step, in radians. (default: 0.1)
    pub explore_turn: f32,
    /// What an explorer's heading does after line 8 slid it along an obstacle (reading, see
    /// MODEL.md). (default: "tangent")
    pub slide_heading: SlideHeading,
}

/// What an explorer's heading does after line 8 slid it along an obstacle
/// (`extractor.slide_heading`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SlideHeading {
    /// The walk met the obstacle: the explorer reacts as one whose step a wall cut does
    /// (`robots.wall_reaction`), at its next step, having slid on in this one.
    WallReaction,
    /// The heading becomes the direction the robot slid in (along the obstacle).
    Tangent,
    /// The heading is kept, into the obstacle.
    Keep,
}

impl Default for ExtractorParams {
    fn default() -> Self {
        ExtractorParams {
            explore_intensity: 0.3,
            mine_intensity_far: 0.6,
            return_intensity_empty: 0.5,
            energy_margin: 1.5,
            recharge_below: 0.9,
            explore_turn: 0.1,
            slide_heading: SlideHeading::Tangent,
        }
    }
}

impl ExtractorParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("extractor.explore_intensity", self.explore_intensity, 0.0, 1.0, "0 ≤ value ≤ 1")?;
        check_range("extractor.mine_intensity_far", self.mine_intensity_far, 0.0, 1.0, "0 ≤ value ≤ 1")?;
        check_range("extractor.return_intensity_empty", self.return_intensity_empty, 0.0, 1.0, "0 ≤ value ≤ 1")?;
        check_range("extractor.energy_margin", self.energy_margin, 1.0, f32::MAX, "≥ 1")?;
        check_range("extractor.recharge_below", self.recharge_below, 0.0, 1.0, "0 ≤ value ≤ 1")?;
        check_range("extractor.explore_turn", self.explore_turn, 0.0, core::f32::consts::PI, "0 ≤ value ≤ π")?;
        Ok(())
    }
}

/// A usable mine (not empty) within perception range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MineSighting {
    /// Vector from the robot to the mine.
    pub offset: Vec2,
    /// `1 − distance / perception range`, in `[0, 1]`.
    pub closeness: f32,
}

/// What an extractor robot perceives of itself and its surroundings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtractorPerception {
    /// What it is doing now.
    pub current: Activity,
    /// Energy `E`.
    pub energy: f32,
    /// `E_max`.
    pub energy_max: f32,
    /// The energy the way back to the base needs.
    pub energy_to_base: f32,
    /// Volume in the container, `V`.
    pub load: f32,
    /// `V_max`.
    pub load_max: f32,
    /// Inside the base.
    pub at_base: bool,
    /// Unit direction to the base, from the base's localisation signal.
    pub to_base: Vec2,
    /// At a mine that is not empty.
    pub at_mine: bool,
    /// The nearest usable mine perceived.
    pub mine: Option<MineSighting>,
    /// The explore heading (unit).
    pub heading: Vec2,
}

/// The extractor robots' task set.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExtractorTasks {
    /// Intensities and thresholds.
    pub params: ExtractorParams,
}

impl TaskSet for ExtractorTasks {
    type Perception = ExtractorPerception;

    fn tasks(&self) -> &[TaskInfo] {
        &INFO
    }

    /// `Cond`, `Int` and the goal vector of the seven behaviours (Fig. 4, as `READING.md` reads
    /// it); `Int` is clamped to `[0, 1]`.
    #[inline]
    fn evaluate(&self, p: &ExtractorPerception, out: &mut [Candidate]) {
        let q = &self.params;
        let (sees_mine, closeness, to_mine) = match p.mine {
            Some(m) => (true, m.closeness, m.offset.normalize_or_zero()),
            None => (false, 0.0, Vec2::ZERO),
        };
        let recharging = matches!(
            p.current,
            Activity::Task(id) if id == ExtractorTask::Recharge.id() || id == ExtractorTask::MoveToBase.id()
        );
        let has_load = p.load > 0.0;
        let full = p.load >= p.load_max;
        let recharge =
            p.at_base && p.energy < p.energy_max && (recharging || p.energy < q.recharge_below * p.energy_max);
        let move_to_base = !p.at_base && p.energy < q.energy_margin * p.energy_to_base;
        let far = q.mine_intensity_far;
        let fill = if p.load_max > 0.0 { p.load / p.load_max } else { 1.0 };
        let empty = q.return_intensity_empty;
        use ExtractorTask::*;
        let rows = [
            (Recharge, recharge, 1.0, Vec2::ZERO),
            (MoveToBase, move_to_base, 1.0, p.to_base),
            (Explore, true, q.explore_intensity, p.heading),
            (MoveToMine, sees_mine && !p.at_mine && !full, far + (1.0 - far) * closeness, to_mine),
            (LoadContainer, p.at_mine && !full, 1.0, Vec2::ZERO),
            (ReturnToBase, has_load && !p.at_base && (full || !p.at_mine), empty + (1.0 - empty) * fill, p.to_base),
            (Unload, p.at_base && has_load, 1.0, Vec2::ZERO),
        ];
        for (slot, (task, triggered, intensity, goal)) in out.iter_mut().zip(rows) {
            let info = INFO[task as usize];
            *slot = Candidate {
                task: task.id(),
                survival: info.survival,
                motion: info.motion,
                triggered,
                intensity: intensity.clamp(0.0, 1.0),
                goal,
            };
        }
    }
}

/// The extractor's events in one step, for its interactive satisfaction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExtractorEvents {
    /// It loaded at its mine and was served its full rate.
    pub loading_served: bool,
    /// Its mine is empty or saturated (it loaded less than its rate, or found the mine empty).
    pub mine_trouble: bool,
    /// It wanted to move and another robot blocked it.
    pub hindered: bool,
    /// The call it follows altruistically, `I_p`, when that call is rising.
    pub rising_call: Option<f32>,
}

/// §4.1: which rule gives the extractor's `I` this step.
pub fn extractor_interaction(e: &ExtractorEvents) -> Interaction {
    if e.mine_trouble {
        Interaction::Hindered
    } else if e.loading_served {
        Interaction::AtExploitableMine
    } else if e.hindered {
        Interaction::Hindered
    } else if let Some(call) = e.rising_call {
        Interaction::Relaying(call)
    } else {
        Interaction::None
    }
}

/// Explore: the next heading of a correlated random walk, the last one turned by a random angle of
/// standard deviation about `turn` (a sum of two uniforms, so no distribution crate is needed).
#[inline(always)]
pub fn explore_heading<R: Rng + ?Sized>(heading: Vec2, turn: f32, rng: &mut R) -> Vec2 {
    let angle = explore_turn_angle(turn, rng);
    turned_heading(heading, unit_at_angle(angle))
}

/// Explore's random turn: the sum of two uniforms on `[−a, a]`, which has standard deviation
/// `a·√(2/3)`, with `a` chosen to make that `turn`; two draws of the generator.
#[inline(always)]
pub fn explore_turn_angle<R: Rng + ?Sized>(turn: f32, rng: &mut R) -> f32 {
    let a = turn * 1.224_745;
    symmetric_uniform(a, rng) + symmetric_uniform(a, rng)
}

/// The last heading (normalised; `+x` when zero) turned by the unit vector `unit`
/// ([`explore_heading`]'s last step).
#[inline(always)]
pub fn turned_heading(heading: Vec2, unit: Vec2) -> Vec2 {
    let h = if heading.length_squared() > 0.0 { heading.normalize() } else { Vec2::X };
    unit.rotate(h)
}

/// A uniform draw on `[−a, a]` (`a ≥ 0`): rand's `random_range(-a..=a)` for `f32` to the bit —
/// 23 random bits as a float in `[1, 2)`, minus 1, times `a − (−a)`, plus `−a` — without its range
/// checks, one draw of the generator.
#[inline]
pub fn symmetric_uniform<R: Rng + ?Sized>(a: f32, rng: &mut R) -> f32 {
    let (low, high) = (-a, a);
    let unit = f32::from_bits((rng.next_u32() >> 9) | 0x3f80_0000) - 1.0;
    unit * (high - low) + low
}

/// FreeBSD's `__kernel_cosdf` and `__kernel_sindf` at `x` (`|x| ≤ π/4`): `(cos x, sin x)` in
/// `f64`, in one lane (`f64`) or four (`f64x4`); `k` makes a constant.
#[inline(always)]
pub(crate) fn sin_cos_kernel<T: Copy + core::ops::Add<Output = T> + core::ops::Mul<Output = T>>(
    x: T,
    k: impl Fn(f64) -> T,
) -> (T, T) {
    // |sin(x)/x − s(x)| < 2⁻³⁷·⁵ and |cos(x) − c(x)| < 2⁻³⁴·¹ on [−π/4, π/4].
    const S1: f64 = -0.166_666_666_416_265_24;
    const S2: f64 = 0.008_333_329_385_889_463;
    const S3: f64 = -0.000_198_393_348_360_966_32;
    const S4: f64 = 0.000_002_718_311_493_989_822;
    const C0: f64 = -0.499_999_997_251_031;
    const C1: f64 = 0.041_666_623_323_739_06;
    const C2: f64 = -0.001_388_676_377_460_993;
    const C3: f64 = 0.000_024_390_448_796_277_41;
    let z = x * x;
    let w = z * z;
    let s = z * x;
    let sin = (x + s * (k(S1) + z * k(S2))) + s * w * (k(S3) + z * k(S4));
    let cos = ((k(1.0) + z * k(C0)) + w * k(C1)) + (w * z) * (k(C2) + z * k(C3));
    (cos, sin)
}

/// The unit vector at `angle`, `(cos, sin)`: [`Vec2::from_angle`] to the bit, cheaper for
/// `|angle| ≤ π/4` (every explore turn at the default `explore_turn`). There libm's `sincosf`
/// evaluates two minimax polynomials in `f64` (FreeBSD's `__kernel_sindf` and `__kernel_cosdf`,
/// `sin_cos_kernel`) after a range check and a call; this evaluates them inline. Other angles,
/// and NaN, go through `from_angle`.
#[inline]
pub fn unit_at_angle(angle: f32) -> Vec2 {
    let magnitude = angle.to_bits() & 0x7fff_ffff;
    if magnitude > 0x3f49_0fda {
        return Vec2::from_angle(angle);
    }
    if magnitude < 0x3980_0000 {
        // |angle| < 2⁻¹²: sin rounds to the angle and cos to 1.
        return Vec2::new(1.0, angle);
    }
    let (cos, sin) = sin_cos_kernel(angle as f64, |c| c);
    let (cos, sin) = (cos as f32, sin as f32);
    Vec2::new(cos, sin)
}

/// A uniformly random unit heading.
pub fn random_heading<R: Rng + ?Sized>(rng: &mut R) -> Vec2 {
    Vec2::from_angle(rng.random_range(-core::f32::consts::PI..core::f32::consts::PI))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_uniform_is_rands_random_range_to_the_bit() {
        use rand::SeedableRng;
        for a in [0.0f32, 1e-6, 0.1 * 1.224_745, 0.5, 1.0, std::f32::consts::PI * 1.224_745] {
            let mut ours = rand_pcg::Pcg32::seed_from_u64(17);
            let mut rands = ours.clone();
            for _ in 0..20_000 {
                let (x, y) = (symmetric_uniform(a, &mut ours), rands.random_range(-a..=a));
                assert_eq!(x.to_bits(), y.to_bits(), "a = {a}");
                assert!((-a..=a).contains(&x));
            }
        }
    }

    #[test]
    fn unit_at_angle_is_from_angle_to_the_bit() {
        // Every 97th f32 bit pattern of [0, π/4 + a little] and its negative, the range's edges,
        // tiny and special values: the same bits as glam's `from_angle` (libm's `sincosf`).
        let check = |angle: f32| {
            let (fast, reference) = (unit_at_angle(angle), Vec2::from_angle(angle));
            assert_eq!(
                (fast.x.to_bits(), fast.y.to_bits()),
                (reference.x.to_bits(), reference.y.to_bits()),
                "angle {angle:e} ({:#x})",
                angle.to_bits()
            );
        };
        let top = 0x3f49_0fdau32 + 4096;
        for bits in (0..=top).step_by(97) {
            check(f32::from_bits(bits));
            check(-f32::from_bits(bits));
        }
        for bits in [0x3f49_0fd9, 0x3f49_0fda, 0x3f49_0fdb, 0x397f_ffff, 0x3980_0000, 0x3980_0001, 1, 0x0010_0000] {
            check(f32::from_bits(bits));
            check(-f32::from_bits(bits));
        }
        for angle in [0.0, -0.0, 0.1, 0.245, 1.0, -2.5, 3.0, 100.0, f32::MIN_POSITIVE] {
            check(angle);
        }
        let nan = unit_at_angle(f32::NAN);
        assert!(nan.x.is_nan() && nan.y.is_nan());
    }
    use crate::altruism::SignalSummary;
    use crate::params::ModelParams;
    use crate::selection::select;
    use rand::SeedableRng;

    fn base_perception() -> ExtractorPerception {
        ExtractorPerception {
            current: Activity::Task(ExtractorTask::Explore.id()),
            energy: 100.0,
            energy_max: 100.0,
            energy_to_base: 10.0,
            load: 0.0,
            load_max: 1.0,
            at_base: false,
            to_base: Vec2::X,
            at_mine: false,
            mine: None,
            heading: Vec2::Y,
        }
    }

    fn choose(p: &ExtractorPerception, personal: f32) -> Activity {
        let tasks = ExtractorTasks::default();
        let mut c =
            [Candidate { task: 0, survival: false, motion: false, triggered: false, intensity: 0.0, goal: Vec2::ZERO };
                7];
        tasks.evaluate(p, &mut c);
        let st = crate::selection::SelectionState {
            current: p.current,
            followed: None,
            personal,
            altruism_blocked: false,
            calling: false,
        };
        select(&st, &c, &SignalSummary::default(), &ModelParams::default(), true).activity
    }

    #[test]
    fn extractor_cycle_explore_mine_load_return_unload() {
        let mut p = base_perception();
        assert_eq!(choose(&p, 0.5), Activity::Task(ExtractorTask::Explore.id()));
        p.mine = Some(MineSighting { offset: Vec2::new(-3.0, 0.0), closeness: 0.5 });
        // Int(move-to-mine) = 0.6 + 0.4·0.5 = 0.8 > P = 0.5
        assert_eq!(choose(&p, 0.5), Activity::Task(ExtractorTask::MoveToMine.id()));
        p.at_mine = true;
        p.current = Activity::Task(ExtractorTask::MoveToMine.id());
        assert_eq!(choose(&p, 0.99), Activity::Task(ExtractorTask::LoadContainer.id()));
        p.current = Activity::Task(ExtractorTask::LoadContainer.id());
        p.load = 1.0;
        assert_eq!(choose(&p, 1.0), Activity::Task(ExtractorTask::ReturnToBase.id()));
        p.current = Activity::Task(ExtractorTask::ReturnToBase.id());
        p.at_mine = false;
        p.mine = None;
        p.at_base = true;
        assert_eq!(choose(&p, 1.0), Activity::Task(ExtractorTask::Unload.id()));
    }

    #[test]
    fn low_energy_sends_the_robot_home_and_it_recharges_to_full() {
        let mut p = base_perception();
        p.energy = 14.0; // < 1.5 · 10
        assert_eq!(choose(&p, 1.0), Activity::Task(ExtractorTask::MoveToBase.id()));
        p.at_base = true;
        p.current = Activity::Task(ExtractorTask::MoveToBase.id());
        assert_eq!(choose(&p, 1.0), Activity::Task(ExtractorTask::Recharge.id()));
        p.current = Activity::Task(ExtractorTask::Recharge.id());
        p.energy = 95.0; // above recharge_below·E_max, but recharging goes on to E_max
        assert_eq!(choose(&p, 1.0), Activity::Task(ExtractorTask::Recharge.id()));
        p.energy = 100.0;
        assert_eq!(choose(&p, 1.0), Activity::Task(ExtractorTask::Explore.id()));
    }

    #[test]
    fn interaction_priorities() {
        let e = ExtractorEvents { loading_served: true, ..Default::default() };
        assert_eq!(extractor_interaction(&e), Interaction::AtExploitableMine);
        let e = ExtractorEvents { loading_served: true, mine_trouble: true, ..Default::default() };
        assert_eq!(extractor_interaction(&e), Interaction::Hindered);
        let e = ExtractorEvents { hindered: true, rising_call: Some(0.8), ..Default::default() };
        assert_eq!(extractor_interaction(&e), Interaction::Hindered);
        let e = ExtractorEvents { rising_call: Some(0.8), ..Default::default() };
        assert_eq!(extractor_interaction(&e), Interaction::Relaying(0.8));
        assert_eq!(extractor_interaction(&ExtractorEvents::default()), Interaction::None);
    }

    #[test]
    fn explore_heading_stays_unit_and_turns_within_bounds() {
        let mut rng = rand_pcg::Pcg32::seed_from_u64(3);
        let mut h = Vec2::X;
        for _ in 0..1000 {
            let n = explore_heading(h, 0.35, &mut rng);
            assert!((n.length() - 1.0).abs() < 1e-4);
            // at most 2·0.35·1.2247 ≈ 0.857 rad of turn
            assert!(n.angle_to(h).abs() <= 0.86);
            h = n;
        }
    }
}
