//! D* Lite on a building-sized map: the first plan, and the replan after an object appears,
//! against A* from scratch on the changed map. Cells expanded are printed once per case.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use dikslam::geometry::Pose2;
use dikslam::nav::{CostParams, Costmap, LivePlanner, astar};
use dikslam::slam::{FREE, OCCUPIED, OccupancyMap};
use std::hint::black_box;

const RES_M: f64 = 0.05;

/// Marks the axis-aligned rectangle [x0, x1] × [y0, y1] (metres) with `value`.
fn fill(m: &mut OccupancyMap, (x0, y0): (f64, f64), (x1, y1): (f64, f64), value: i8) {
    let (cx0, cy0) = m.world_to_cell_unbounded(x0, y0);
    let (cx1, cy1) = m.world_to_cell_unbounded(x1, y1);
    for y in cy0..=cy1 {
        for x in cx0..=cx1 {
            if m.contains(x, y) {
                m.set(x, y, value).expect("inside");
            }
        }
    }
}

/// A 60 m × 30 m floor: a 4 m passage along its length, ten 6 m rooms on each side with 1 m
/// doors onto it, walls 0.1 m thick.
fn building() -> OccupancyMap {
    let mut m = OccupancyMap::filled(1200, 600, RES_M, Pose2::identity(), FREE).expect("valid");
    let wall = 0.1;
    fill(&mut m, (0.0, 0.0), (60.0, wall), OCCUPIED);
    fill(&mut m, (0.0, 30.0 - wall), (60.0, 30.0), OCCUPIED);
    fill(&mut m, (0.0, 0.0), (wall, 30.0), OCCUPIED);
    fill(&mut m, (60.0 - wall, 0.0), (60.0, 30.0), OCCUPIED);
    for y in [13.0, 17.0] {
        fill(&mut m, (0.0, y), (60.0, y + wall), OCCUPIED);
    }
    for i in 0..10 {
        let x = 6.0 * f64::from(i);
        if i > 0 {
            fill(&mut m, (x, 0.0), (x + wall, 13.0), OCCUPIED);
            fill(&mut m, (x, 17.0), (x + wall, 30.0), OCCUPIED);
        }
        fill(&mut m, (x + 2.5, 13.0), (x + 3.5, 13.0 + wall), FREE);
        fill(&mut m, (x + 2.5, 17.0), (x + 3.5, 17.0 + wall), FREE);
    }
    m
}

fn with_box(map: &OccupancyMap, centre: (f64, f64)) -> OccupancyMap {
    let mut m = map.clone();
    let h = 0.3;
    fill(
        &mut m,
        (centre.0 - h, centre.1 - h),
        (centre.0 + h, centre.1 + h),
        OCCUPIED,
    );
    m
}

fn bench_nav(c: &mut Criterion) {
    let map = building();
    let params = CostParams::default();
    // From a room at the west end, south side, to a room at the east end, north side.
    let (from, to) = ((3.0, 5.0), (57.0, 25.0));
    let mut planned = LivePlanner::new(&map, params, from, to).expect("inside");
    let first = planned.plan().expect("a path");
    // The robot has driven into the passage; a box appears on its current path about 2 m
    // ahead (near) or 30 m ahead (far).
    let robot = (10.0, 15.0);
    planned.move_start(robot).expect("inside");
    let current = planned.plan().expect("a path");
    let ahead = |metres: f64| {
        let k = ((metres / RES_M) as usize).min(current.poses.len() - 1);
        (current.poses[k].x, current.poses[k].y)
    };
    let near = with_box(&map, ahead(2.0));
    let far = with_box(&map, ahead(30.0));

    eprintln!(
        "nav bench: map {}x{} cells at {RES_M} m; first plan {} cells expanded, length {:.2} m",
        map.width, map.height, first.cells_expanded, first.length_m
    );
    for (name, changed) in [("near", &near), ("far", &far)] {
        let mut p = planned.clone();
        let up = p.update_map(changed).expect("same grid");
        let replan = p.plan().expect("a path");
        let cm = Costmap::from_map(changed, params).expect("valid");
        let start = cm.world_to_cell(robot.0, robot.1).expect("inside");
        let goal = cm.world_to_cell(to.0, to.1).expect("inside");
        let reference = astar(&cm, start, goal).expect("a path");
        eprintln!(
            "nav bench: box {name}: {} cost-map cells changed; plan cost before {:.4}; D* Lite \
             replan {} cells expanded (cost {:.4}), A* from scratch {} (cost {:.4})",
            up.cost_cells_changed,
            current.cost,
            replan.cells_expanded,
            replan.cost,
            reference.expanded,
            reference.path.cost
        );
    }

    let mut group = c.benchmark_group("nav");
    group.sample_size(10);
    group.bench_function("first_plan_with_costmap", |b| {
        b.iter(|| {
            let mut p = LivePlanner::new(black_box(&map), params, from, to).expect("inside");
            black_box(p.plan().expect("a path"))
        })
    });
    let cm = Costmap::from_map(&map, params).expect("valid");
    let (s, g) = (
        cm.world_to_cell(from.0, from.1).expect("inside"),
        cm.world_to_cell(to.0, to.1).expect("inside"),
    );
    group.bench_function("costmap_only", |b| {
        b.iter(|| black_box(Costmap::from_map(black_box(&map), params).expect("valid")))
    });
    group.bench_function("astar_from_scratch", |b| {
        b.iter(|| black_box(astar(&cm, s, g).expect("a path")))
    });
    for (name, changed) in [("near", &near), ("far", &far)] {
        group.bench_function(format!("replan_box_{name}"), |b| {
            b.iter_batched(
                || planned.clone(),
                |mut p| {
                    p.update_map(changed).expect("same grid");
                    black_box(p.plan().expect("a path"))
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench_nav);
criterion_main!(benches);
