//! D* Lite on the simulator's building (the default world rasterised at 0.05 m by
//! `sim::floor_map`): the first plan, then the replan after an object is added on the path
//! (near and far ahead of the robot, or across the hall door the path goes through) or removed
//! beside it, against A* from scratch on the changed map. Cells expanded and path costs are
//! printed once per case.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use dikslam::nav::{CostParams, Costmap, LivePlanner, Plan, astar};
use dikslam::sim::world::{Object, ObjectKind};
use dikslam::sim::{default_world, floor_map, paint_footprint};
use dikslam::slam::{OCCUPIED, OccupancyMap};
use std::hint::black_box;

const RES_M: f64 = 0.05;

/// From the west corner, east along the long passage, to the north corner at the top of the
/// short passage.
const FROM: (f64, f64) = (1.5, 1.3);
const TO: (f64, f64) = (34.3, 16.0);
/// Where the robot has driven to (in the long passage) when the map changes.
const ROBOT: (f64, f64) = (8.0, 1.3);

fn a_box(x_m: f64, y_m: f64, size_m: [f64; 2]) -> Object {
    Object {
        id: 1000,
        kind: ObjectKind::Box,
        zone: "long_passage".into(),
        x_m,
        y_m,
        yaw_rad: 0.0,
        size_m,
        height_m: 0.6,
        material: "cardboard".into(),
    }
}

/// A 0.6 m × 0.45 m box standing on the plan `metres` ahead of its start.
fn box_ahead(plan: &Plan, metres: f64) -> Object {
    let k = ((metres / RES_M) as usize).min(plan.poses.len() - 1);
    let p = plan.poses[k];
    a_box(p.x, p.y, [0.6, 0.45])
}

struct Case {
    name: &'static str,
    map: OccupancyMap,
}

fn bench_nav(c: &mut Criterion) {
    let world = default_world();
    let map = floor_map(&world, RES_M).expect("the default world rasterises");
    let params = CostParams::default();
    let mut planned = LivePlanner::new(&map, params, FROM, TO).expect("inside");
    let first = planned.plan().expect("a path");
    planned.move_start(ROBOT).expect("inside");
    let current = planned.plan().expect("a path");

    let mut cases = Vec::new();
    for (name, metres) in [("add_near", 3.0), ("add_far", 20.0)] {
        let mut m = map.clone();
        paint_footprint(&mut m, &box_ahead(&current, metres).footprint(), OCCUPIED);
        cases.push(Case { name, map: m });
    }
    // A row of boxes across the hall's east door (y 11–13 m), which the plan goes through.
    let mut m = map.clone();
    paint_footprint(
        &mut m,
        &a_box(33.0, 12.0, [0.45, 2.4]).footprint(),
        OCCUPIED,
    );
    cases.push(Case {
        name: "block_door",
        map: m,
    });
    // The long-passage object the current path passes closest to, ahead of the robot.
    let nearest = world
        .objects
        .iter()
        .filter(|o| o.zone == "long_passage" && o.x_m > ROBOT.0 + 2.0)
        .min_by(|a, b| {
            let d = |o: &Object| {
                current
                    .poses
                    .iter()
                    .map(|p| (p.x - o.x_m).hypot(p.y - o.y_m))
                    .fold(f64::INFINITY, f64::min)
            };
            d(a).total_cmp(&d(b))
        })
        .expect("the passage has objects");
    let mut without = world.clone();
    without.objects.retain(|o| o.id != nearest.id);
    cases.push(Case {
        name: "remove_beside",
        map: floor_map(&without, RES_M).expect("rasterises"),
    });

    eprintln!(
        "nav bench: {} map {}x{} cells at {RES_M} m; first plan {} cells expanded, length \
         {:.2} m, cost {:.4}; from the robot at {ROBOT:?}: cost {:.4}, through the hall's \
         east door: {}",
        world.name,
        map.width,
        map.height,
        first.cells_expanded,
        first.length_m,
        first.cost,
        current.cost,
        current
            .poses
            .iter()
            .any(|p| (p.x - 33.0).abs() < 0.1 && (11.0..13.0).contains(&p.y))
    );
    let cm = Costmap::from_map(&map, params).expect("valid");
    let (s, g) = (
        cm.world_to_cell(FROM.0, FROM.1).expect("inside"),
        cm.world_to_cell(TO.0, TO.1).expect("inside"),
    );
    let reference = astar(&cm, s, g).expect("a path");
    eprintln!(
        "nav bench: first plan A* from scratch {} cells expanded (cost {:.4})",
        reference.expanded, reference.path.cost
    );
    for case in &cases {
        let mut p = planned.clone();
        let up = p.update_map(&case.map).expect("same grid");
        let replan = p.plan().expect("a path");
        let cm = Costmap::from_map(&case.map, params).expect("valid");
        let start = cm.world_to_cell(ROBOT.0, ROBOT.1).expect("inside");
        let goal = cm.world_to_cell(TO.0, TO.1).expect("inside");
        let reference = astar(&cm, start, goal).expect("a path");
        eprintln!(
            "nav bench: {}: {} map cells, {} cost-map cells changed; D* Lite replan {} cells \
             expanded (cost {:.4}), A* from scratch {} (cost {:.4})",
            case.name,
            up.map_cells_changed,
            up.cost_cells_changed,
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
            let mut p = LivePlanner::new(black_box(&map), params, FROM, TO).expect("inside");
            black_box(p.plan().expect("a path"))
        })
    });
    group.bench_function("costmap_only", |b| {
        b.iter(|| black_box(Costmap::from_map(black_box(&map), params).expect("valid")))
    });
    group.bench_function("astar_from_scratch", |b| {
        b.iter(|| black_box(astar(&cm, s, g).expect("a path")))
    });
    for case in &cases {
        group.bench_function(format!("replan_{}", case.name), |b| {
            b.iter_batched(
                || planned.clone(),
                |mut p| {
                    p.update_map(&case.map).expect("same grid");
                    black_box(p.plan().expect("a path"))
                },
                BatchSize::LargeInput,
            )
        });
        let changed = Costmap::from_map(&case.map, params).expect("valid");
        let start = changed.world_to_cell(ROBOT.0, ROBOT.1).expect("inside");
        let goal = changed.world_to_cell(TO.0, TO.1).expect("inside");
        group.bench_function(format!("astar_after_{}", case.name), |b| {
            b.iter(|| black_box(astar(&changed, start, goal).expect("a path")))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_nav);
criterion_main!(benches);
