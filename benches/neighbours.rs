//! The neighbour query alone: the simulator's uniform grid against a k-d tree (`kiddo` 6.3) on
//! the same points, the robots of `extractor-large` as placed at 10,000 and 100,000 robots (one
//! robot per 80 cells), with the signal range 8 as radius.
//!
//! Each case is the work of one step's sensing: build the structure over all the points, then a
//! fixed-radius query from every point, visiting every neighbour (index and distance²). The grid
//! uses the simulator's cell (the signal range, 8). kiddo is given its best single-threaded
//! shot: serial construction, unsorted radius query with a reused scratch and a visitor (no result
//! vector). `*/query` cases time the queries alone on a structure built beforehand.
//!
//! `cargo bench --bench neighbours`.

use std::hint::black_box;
use std::time::Duration;

use altruist_sim::{NeighbourGrid, Scenario, Simulation};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec2;
use kiddo::{ImmutableKdTree, MutableKdTree, SquaredEuclidean};

/// The signal range of the scenario: the radius of the query.
const RADIUS: f32 = 8.0;

/// The robots of `extractor-large` with `n` robots, as placed, and the world's size.
fn points(n: u32) -> (Vec<Vec2>, Vec2) {
    let mut scenario = Scenario::builtin("extractor-large").expect("built-in scenario");
    scenario.set_robot_count(n);
    let sim = Simulation::new(&scenario).expect("extractor-large builds");
    (sim.robots().positions().to_vec(), sim.world().raster.world_size())
}

/// Grid: rebuild, then one query per point. Returns (pairs, Σ index, Σ d²) so nothing is elided.
fn grid_all(grid: &mut NeighbourGrid, pts: &[Vec2], rebuild: bool) -> (u64, u64, f32) {
    if rebuild {
        grid.rebuild(pts);
    }
    let (mut pairs, mut ids, mut dist) = (0u64, 0u64, 0.0f32);
    for &p in pts {
        grid.for_each_within(p, RADIUS, |j, _, d2| {
            pairs += 1;
            ids += j as u64;
            dist += d2;
        });
    }
    (pairs, ids, dist)
}

type Immutable = ImmutableKdTree<f32, 2>;
type Mutable = MutableKdTree<f32, 2>;

fn immutable_tree(pts: &[[f32; 2]]) -> Immutable {
    Immutable::builder().with_serial_construction().build_from_slice(pts).expect("kd-tree builds")
}

fn mutable_tree(pts: &[[f32; 2]]) -> Mutable {
    let mut tree = Mutable::default();
    for (i, p) in pts.iter().enumerate() {
        tree.add(p, i as u32).expect("point added");
    }
    tree
}

/// One query per point on a k-d tree, visiting the same (index, d²) as the grid.
macro_rules! tree_all {
    ($tree:expr, $pts:expr) => {{
        let tree = $tree;
        let mut scratch = tree.create_scratch::<SquaredEuclidean<f32>>();
        let (mut pairs, mut ids, mut dist) = (0u64, 0u64, 0.0f32);
        for p in $pts {
            tree.query(p).within::<SquaredEuclidean<f32>>(RADIUS * RADIUS).unsorted().with_scratch(&mut scratch).visit(
                |r| {
                    pairs += 1;
                    ids += r.item as u64;
                    dist += r.distance;
                },
            );
        }
        (pairs, ids, dist)
    }};
}

fn neighbours(c: &mut Criterion) {
    let mut group = c.benchmark_group("neighbours");
    group.sample_size(20);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    for n in [10_000u32, 100_000] {
        let (pts, extent) = points(n);
        let arr: Vec<[f32; 2]> = pts.iter().map(|p| p.to_array()).collect();
        let mut grid = NeighbourGrid::new(extent, RADIUS);

        // The three structures must find the same pairs.
        let g = grid_all(&mut grid, &pts, true);
        let k = tree_all!(&immutable_tree(&arr), &arr);
        let m = tree_all!(&mutable_tree(&arr), &arr);
        assert_eq!((g.0, g.1), (k.0, k.1), "grid and kiddo (immutable) agree");
        assert_eq!((g.0, g.1), (m.0, m.1), "grid and kiddo (mutable) agree");
        eprintln!("{n} points: {} neighbour pairs (self included), {:.1} per point", g.0, g.0 as f64 / n as f64);

        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("grid/build+query", n), &n, |b, _| {
            b.iter(|| black_box(grid_all(&mut grid, black_box(&pts), true)))
        });
        group.bench_with_input(BenchmarkId::new("kiddo-immutable/build+query", n), &n, |b, _| {
            b.iter(|| black_box(tree_all!(&immutable_tree(black_box(&arr)), &arr)))
        });
        group.bench_with_input(BenchmarkId::new("kiddo-mutable/build+query", n), &n, |b, _| {
            b.iter(|| black_box(tree_all!(&mutable_tree(black_box(&arr)), &arr)))
        });

        grid.rebuild(&pts);
        group.bench_with_input(BenchmarkId::new("grid/query", n), &n, |b, _| {
            b.iter(|| black_box(grid_all(&mut grid, black_box(&pts), false)))
        });
        let tree = immutable_tree(&arr);
        group.bench_with_input(BenchmarkId::new("kiddo-immutable/query", n), &n, |b, _| {
            b.iter(|| black_box(tree_all!(&tree, black_box(&arr))))
        });
        group.bench_with_input(BenchmarkId::new("grid/build", n), &n, |b, _| {
            b.iter(|| {
                grid.rebuild(black_box(&pts));
                black_box(grid.cell_order().len())
            })
        });
        group.bench_with_input(BenchmarkId::new("kiddo-immutable/build", n), &n, |b, _| {
            b.iter(|| black_box(immutable_tree(black_box(&arr)).size()))
        });
    }
    group.finish();
}

criterion_group!(benches, neighbours);
criterion_main!(benches);
