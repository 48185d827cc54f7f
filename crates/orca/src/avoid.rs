//! The `orca` robot type: the extractor robots with ORCA's velocity (see the crate documentation).

use std::borrow::Cow;

use altruist_model::{Activity, Decision, ExtractorTask};
use dodgy_2d::{Agent, AvoidanceOptions, Obstacle};
use glam::Vec2;
use smallvec::SmallVec;

use altruist_sim::behaviours::extractor::{Extractor, ExtractorScratch, ExtractorState};
use altruist_sim::fast::FastPaths;
use altruist_sim::scenario::Scenario;
use altruist_sim::scenario::world::builtin_raster;
use altruist_sim::space::raster::Raster;
use altruist_sim::step::avoidance::{Avoidance, WithAvoidance};
use altruist_sim::step::behaviour::{Env, Moved, Sensing};
use altruist_sim::{Behaviour, OrcaParams, RobotId, SimError, Simulation};

/// dodgy_2d's vectors are glam 0.29's (ours are 0.34's): the one conversion each way.
#[inline]
fn to_dodgy(v: Vec2) -> dodgy_2d::Vec2 {
    dodgy_2d::Vec2::new(v.x, v.y)
}

#[inline]
fn from_dodgy(v: dodgy_2d::Vec2) -> Vec2 {
    Vec2::new(v.x, v.y)
}

/// The obstacle cells of a raster merged into rectangles, `[x0, y0, x1, y1]` in cells (`x1`, `y1`
/// exclusive): each row's runs of obstacle cells, a run extended upwards while the row above has
/// the same run. Every obstacle cell is in exactly one rectangle.
pub fn wall_rectangles(raster: &Raster) -> Vec<[u32; 4]> {
    let (w, h) = (raster.width(), raster.height());
    let mut done: Vec<[u32; 4]> = Vec::new();
    // Rectangles still open at the row below, by their run.
    let mut open: Vec<[u32; 4]> = Vec::new();
    let mut runs = Vec::new();
    for y in 0..h {
        runs.clear();
        let mut x = 0;
        while x < w {
            if raster.is_blocked(x as i64, y as i64) {
                let x0 = x;
                while x < w && raster.is_blocked(x as i64, y as i64) {
                    x += 1;
                }
                runs.push((x0, x));
            } else {
                x += 1;
            }
        }
        let mut next = Vec::with_capacity(runs.len());
        for &(x0, x1) in &runs {
            match open.iter().position(|r| r[0] == x0 && r[2] == x1) {
                Some(k) => {
                    let mut r = open.swap_remove(k);
                    r[3] = y + 1;
                    next.push(r);
                }
                None => next.push([x0, y, x1, y + 1]),
            }
        }
        done.append(&mut open);
        open = next;
    }
    done.append(&mut open);
    done.sort_unstable_by_key(|r| (r[1], r[0]));
    done
}

/// The walls as ORCA obstacles: rectangles in world units with a coarse bucket index, so that a
/// robot is given only the walls within its reach.
#[derive(Clone, Debug)]
pub struct WallRects {
    /// `[min.x, min.y, max.x, max.y]`, world units.
    rects: Vec<[f32; 4]>,
    /// The same as counter-clockwise closed polygons.
    polygons: Vec<Obstacle>,
    bucket: f32,
    columns: u32,
    rows: u32,
    /// Rectangle indices per bucket (compressed rows: `starts[b]..starts[b + 1]` in `members`).
    starts: Vec<u32>,
    members: Vec<u32>,
}

impl WallRects {
    /// Bucket side, world units.
    const BUCKET: f32 = 4.0;

    /// The walls of `raster` and the world's edges (cells outside the raster are obstacles).
    pub fn new(raster: &Raster) -> WallRects {
        let c = raster.cell_size();
        let size = raster.world_size();
        let mut rects: Vec<[f32; 4]> = wall_rectangles(raster)
            .into_iter()
            .map(|[x0, y0, x1, y1]| [x0 as f32 * c, y0 as f32 * c, x1 as f32 * c, y1 as f32 * c])
            .collect();
        // The world's edges, one cell thick, outside it.
        rects.push([-c, -c, size.x + c, 0.0]);
        rects.push([-c, size.y, size.x + c, size.y + c]);
        rects.push([-c, 0.0, 0.0, size.y]);
        rects.push([size.x, 0.0, size.x + c, size.y]);
        let polygons = rects
            .iter()
            .map(|&[x0, y0, x1, y1]| Obstacle::Closed {
                vertices: vec![
                    dodgy_2d::Vec2::new(x0, y0),
                    dodgy_2d::Vec2::new(x1, y0),
                    dodgy_2d::Vec2::new(x1, y1),
                    dodgy_2d::Vec2::new(x0, y1),
                ],
            })
            .collect();
        let bucket = Self::BUCKET;
        let columns = ((size.x / bucket).ceil() as u32).max(1);
        let rows = ((size.y / bucket).ceil() as u32).max(1);
        let span = |lo: f32, hi: f32, n: u32| {
            let a = ((lo / bucket).floor().max(0.0) as u32).min(n - 1);
            let b = ((hi / bucket).floor().max(0.0) as u32).min(n - 1);
            a..=b
        };
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); (columns * rows) as usize];
        for (k, r) in rects.iter().enumerate() {
            for by in span(r[1], r[3], rows) {
                for bx in span(r[0], r[2], columns) {
                    lists[(by * columns + bx) as usize].push(k as u32);
                }
            }
        }
        let mut starts = Vec::with_capacity(lists.len() + 1);
        let mut members = Vec::new();
        for l in &lists {
            starts.push(members.len() as u32);
            members.extend_from_slice(l);
        }
        starts.push(members.len() as u32);
        WallRects { rects, polygons, bucket, columns, rows, starts, members }
    }

    /// Number of rectangles (the world's four edges included).
    pub fn len(&self) -> usize {
        self.rects.len()
    }

    /// Whether there is none (never: the edges are always there).
    pub fn is_empty(&self) -> bool {
        self.rects.is_empty()
    }

    /// The rectangles, `[min.x, min.y, max.x, max.y]` in world units.
    pub fn rects(&self) -> &[[f32; 4]] {
        &self.rects
    }

    /// The rectangles within `range` of `p`, ascending, into `out`.
    pub fn near(&self, p: Vec2, range: f32, out: &mut NearWalls) {
        out.clear();
        let cell = |v: f32, n: u32| ((v / self.bucket).floor().max(0.0) as u32).min(n - 1);
        let (bx0, bx1) = (cell(p.x - range, self.columns), cell(p.x + range, self.columns));
        let (by0, by1) = (cell(p.y - range, self.rows), cell(p.y + range, self.rows));
        for by in by0..=by1 {
            for bx in bx0..=bx1 {
                let b = (by * self.columns + bx) as usize;
                for &k in &self.members[self.starts[b] as usize..self.starts[b + 1] as usize] {
                    let [x0, y0, x1, y1] = self.rects[k as usize];
                    let q = Vec2::new(p.x.clamp(x0, x1), p.y.clamp(y0, y1));
                    if q.distance_squared(p) <= range * range {
                        out.push(k);
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}

/// Neighbours ORCA takes without a heap allocation (RVO2's usual 10 fit).
const INLINE_NEIGHBOURS: usize = 16;
/// Wall rectangles ORCA takes without a heap allocation.
const INLINE_WALLS: usize = 32;

/// The wall rectangles near a robot ([`WallRects::near`]): on the stack up to 32.
pub type NearWalls = SmallVec<[u32; INLINE_WALLS]>;

/// ORCA's collision avoidance as a layer over the extractor robots of §4.1 (see the module
/// documentation): the `orca` robot type is [`OrcaRobots`].
#[derive(Clone, Debug)]
pub struct Orca {
    params: OrcaParams,
    walls: WallRects,
}

/// The `orca` robot type: the extractor robots whose displacement is ORCA's.
pub type OrcaRobots = WithAvoidance<Extractor, Orca>;

// They keep the extractor's lane path: checked as the crate compiles.
const _: () = assert!(<<OrcaRobots as Behaviour>::Fast as FastPaths<OrcaRobots>>::IN_LANES);

impl Orca {
    /// ORCA for `scenario` (its `orca` parameters) on `raster`.
    pub fn new(scenario: &Scenario, raster: &Raster) -> Orca {
        Orca { params: scenario.orca, walls: WallRects::new(raster) }
    }

    /// The ORCA robots of `scenario` on `raster`.
    pub fn robots(scenario: &Scenario, raster: &Raster) -> OrcaRobots {
        WithAvoidance { behaviour: Extractor::new(scenario), avoidance: Orca::new(scenario, raster) }
    }

    /// A simulation of the ORCA robots of `scenario` on its built-in map.
    pub fn simulation(scenario: &Scenario) -> Result<Simulation<OrcaRobots>, SimError> {
        match builtin_raster(&scenario.world.map)? {
            Some(raster) => Orca::simulation_on(scenario, raster),
            None => Err(SimError::MapNotLoaded),
        }
    }

    /// A simulation of the ORCA robots of `scenario` on `raster`.
    pub fn simulation_on(scenario: &Scenario, raster: Raster) -> Result<Simulation<OrcaRobots>, SimError> {
        let robots = Orca::robots(scenario, &raster);
        Simulation::with_behaviour_on(scenario, raster, robots)
    }

    /// The walls as ORCA sees them.
    pub fn walls(&self) -> &WallRects {
        &self.walls
    }

    /// ORCA's velocity for a robot at `p` with last displacement `velocity` that prefers
    /// `preferred`, among `neighbours` (offset from `p`, their last displacement), nearest first.
    fn velocity(&self, env: &Env<'_>, p: Vec2, velocity: Vec2, preferred: Vec2, neighbours: &[(Vec2, Vec2)]) -> Vec2 {
        let r = &env.scenario.robots;
        let o = &self.params;
        let max_speed = o.max_speed * r.speed;
        let me = Agent {
            position: to_dodgy(p),
            velocity: to_dodgy(velocity),
            radius: r.radius,
            avoidance_responsibility: 1.0,
        };
        let sum_radius2 = (2.0 * r.radius) * (2.0 * r.radius);
        let agents: SmallVec<[Cow<'_, Agent>; INLINE_NEIGHBOURS]> = neighbours
            .iter()
            .filter(|(offset, v)| {
                // dodgy_2d draws a direction from rand's thread generator when two robots are in
                // contact and their relative velocity, less the offset, is zero (time step 1): no
                // run could be repeated. Such a neighbour is left to the physics (it cannot
                // overlap anyway); the test is dodgy_2d's own, in the same arithmetic.
                let relative = (p + *offset) - p;
                if relative.length_squared() > sum_radius2 {
                    return true;
                }
                let u = (velocity - *v) - relative;
                let recip = 1.0 / u.length_squared().sqrt();
                recip.is_finite() && recip > 0.0
            })
            .map(|&(offset, v)| {
                Cow::Owned(Agent {
                    position: to_dodgy(p + offset),
                    velocity: to_dodgy(v),
                    radius: r.radius,
                    avoidance_responsibility: 1.0,
                })
            })
            .collect();
        let mut near = NearWalls::new();
        self.walls.near(p, o.obstacle_time_horizon * max_speed + r.radius, &mut near);
        let obstacles: SmallVec<[Cow<'_, Obstacle>; INLINE_WALLS]> =
            near.iter().map(|&k| Cow::Borrowed(&self.walls.polygons[k as usize])).collect();
        let options = AvoidanceOptions {
            obstacle_margin: r.radius,
            time_horizon: o.time_horizon,
            obstacle_time_horizon: o.obstacle_time_horizon,
        };
        let v = from_dodgy(me.compute_avoiding_velocity(
            &agents,
            &obstacles,
            to_dodgy(preferred),
            max_speed,
            1.0,
            &options,
        ));
        if v.is_finite() { v.clamp_length_max(r.speed) } else { Vec2::ZERO }
    }
}

/// Whether `activity` moves the robot (every extractor task but loading, unloading and
/// recharging, and altruism).
fn moving(activity: Activity) -> bool {
    match activity {
        Activity::Altruism => true,
        Activity::Idle => false,
        Activity::Task(id) => {
            ![ExtractorTask::LoadContainer, ExtractorTask::Unload, ExtractorTask::Recharge].iter().any(|t| t.id() == id)
        }
    }
}

impl Avoidance<Extractor> for Orca {
    fn avoid(
        &self,
        env: &Env<'_>,
        robot: &Sensing<'_, ExtractorState>,
        decision: &Decision,
        displacement: Vec2,
        scratch: &mut ExtractorScratch,
    ) -> Vec2 {
        let o = &self.params;
        // The `neighbour_count` nearest, ties by id, kept sorted as they come: the first
        // `neighbour_count` of all of them sorted (a total order), without holding the others.
        let keep = o.neighbour_count as usize;
        let mut near: SmallVec<[(f32, RobotId, Vec2, Vec2); INLINE_NEIGHBOURS]> = SmallVec::new();
        robot.neighbours.for_each_within(o.neighbour_distance, |n| {
            let entry = (n.distance_squared, n.robot_id, n.offset, n.state.velocity);
            let before = |a: &(f32, RobotId, Vec2, Vec2)| a.0.total_cmp(&entry.0).then(a.1.cmp(&entry.1)).is_lt();
            let at = near.partition_point(before);
            if at < keep {
                if near.len() == keep {
                    near.pop();
                }
                near.insert(at, entry);
            }
        });
        let neighbours: SmallVec<[(Vec2, Vec2); INLINE_NEIGHBOURS]> =
            near.iter().map(|&(_, _, offset, v)| (offset, v)).collect();
        let v = self.velocity(env, robot.position, robot.state.velocity, displacement, &neighbours);
        // As the paper's explorer that slides along an obstacle takes the sliding direction as its
        // heading (the extractor's reading), an explorer that ORCA turns takes ORCA's direction:
        // else one heading into a wall would stand before it (ORCA never lets it touch the wall,
        // so the wall reaction after a cut step never comes).
        if decision.activity == Activity::Task(ExtractorTask::Explore.id())
            && v.length_squared() > 0.0
            && v != displacement
        {
            scratch.heading = v.normalize_or(scratch.heading);
        }
        v
    }

    fn moved(&self, moved: &mut Moved) {
        // ORCA holds a robot back without the physics refusing its move: for the hybrid's signals,
        // a moving task that did not move is hindered.
        if !moved.moved && moving(moved.activity) {
            moved.hindered = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_cells_merge_into_few_rectangles_that_cover_them_exactly() {
        let rows = ["#######", "#..#..#", "#..#..#", "#.....#", "#######"];
        let raster = Raster::from_ascii(&rows, 1.0).unwrap();
        let rects = wall_rectangles(&raster);
        // Bottom row, top row, left and right columns between them, the stub in the middle.
        assert_eq!(rects, vec![[0, 0, 7, 1], [0, 1, 1, 4], [6, 1, 7, 4], [3, 2, 4, 4], [0, 4, 7, 5]]);
        let mut covered = [0u32; 35];
        for [x0, y0, x1, y1] in rects {
            for y in y0..y1 {
                for x in x0..x1 {
                    covered[(y * 7 + x) as usize] += 1;
                }
            }
        }
        for y in 0..5 {
            for x in 0..7 {
                assert_eq!(covered[(y * 7 + x) as usize], raster.is_blocked(x, y) as u32, "cell {x},{y}");
            }
        }
        let walls = WallRects::new(&raster);
        assert_eq!(walls.len(), 5 + 4);
        let mut out = NearWalls::new();
        walls.near(Vec2::new(1.5, 1.5), 0.6, &mut out);
        // The bottom row and the left column only (the world's edges are a cell further).
        assert_eq!(out[..], [0, 1]);
    }

    #[test]
    fn a_robot_alone_goes_at_its_preferred_velocity_and_slows_for_one_in_its_way() {
        let mut s = altruist_sim::scenario::corridor_on(altruist_sim::PhysicsKind::Continuous);
        s.world.map = altruist_sim::MapSpec::Corridor { length: 40, width: 9 };
        s.world.mines[0].position = [39.5, 5.5];
        let raster = builtin_raster(&s.world.map).unwrap().unwrap();
        let orca = Orca::new(&s, &raster);
        let world = altruist_sim::World::new(&s, raster.clone()).unwrap();
        let env = Env { scenario: &s, world: &world, step: 0 };
        let p = Vec2::new(20.0, 5.0);
        let pref = Vec2::new(0.5, 0.0);
        assert_eq!(orca.velocity(&env, p, pref, pref, &[]), pref);
        // A robot 2 ahead coming straight at it: ORCA turns it aside (reciprocally, half each).
        let v = orca.velocity(&env, p, pref, pref, &[(Vec2::new(2.0, 0.0), -pref)]);
        assert!(v.y.abs() > 0.05 && v.x < 0.5, "{v}");
    }

    #[test]
    fn moving_tasks_are_the_ones_with_a_motion() {
        assert!(moving(Activity::Altruism));
        assert!(moving(Activity::Task(ExtractorTask::Explore.id())));
        assert!(!moving(Activity::Task(ExtractorTask::Unload.id())));
        assert!(!moving(Activity::Idle));
    }
}
