use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(1e-12..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn info(sigma_xy: f64, sigma_theta: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(
        1.0 / (sigma_xy * sigma_xy),
        1.0 / (sigma_xy * sigma_xy),
        1.0 / (sigma_theta * sigma_theta),
    ))
}

/// A square of side 5 m walked in 0.5 m steps (40 poses, back to the start).
fn square_truth() -> Vec<Pose2> {
    let mut poses = vec![Pose2::identity()];
    for k in 0..40 {
        let turn = if k % 10 == 9 {
            std::f64::consts::FRAC_PI_2
        } else {
            0.0
        };
        let last = *poses.last().unwrap();
        poses.push(last.compose(&Pose2::new(0.5, 0.0, turn)));
    }
    poses
}

/// A graph with odometry edges from noisy increments; nodes initialised by dead reckoning.
fn odometry_graph(truth: &[Pose2], seed: u64, sxy: f64, sth: f64, bias: f64) -> PoseGraph {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut g = PoseGraph::new();
    g.add_node(truth[0]).unwrap();
    for k in 1..truth.len() {
        let d = truth[k - 1].between(&truth[k]);
        let z = Pose2::new(
            d.x + sxy * gauss(&mut rng),
            d.y + sxy * gauss(&mut rng),
            d.theta + sth * gauss(&mut rng) + bias,
        );
        let prev = g.nodes()[k - 1];
        g.add_node(prev.compose(&z)).unwrap();
        g.add_edge(Edge {
            from: k - 1,
            to: k,
            measurement: z,
            information: info(sxy, sth),
            kind: EdgeKind::Odometry,
        })
        .unwrap();
    }
    g
}

fn rmse(g: &PoseGraph, truth: &[Pose2]) -> f64 {
    let s: f64 = g
        .nodes()
        .iter()
        .zip(truth)
        .map(|(a, b)| a.distance(b).powi(2))
        .sum();
    (s / truth.len() as f64).sqrt()
}

fn loop_edge(truth: &[Pose2], from: usize, to: usize) -> Edge {
    Edge {
        from,
        to,
        measurement: truth[from].between(&truth[to]),
        information: info(0.02, 0.01),
        kind: EdgeKind::Loop,
    }
}

#[test]
fn jacobians_match_finite_differences() {
    let xi = Pose2::new(0.3, -0.7, 0.9);
    let xj = Pose2::new(1.4, 0.2, -2.0);
    let z = Pose2::new(0.5, 0.4, 0.3);
    let (e0, a, b) = edge_error(&xi, &xj, &z);
    let h = 1e-6;
    for k in 0..3 {
        let bump = |p: &Pose2| {
            let mut v = [p.x, p.y, p.theta];
            v[k] += h;
            Pose2::new(v[0], v[1], v[2])
        };
        let (ei, _, _) = edge_error(&bump(&xi), &xj, &z);
        let (ej, _, _) = edge_error(&xi, &bump(&xj), &z);
        for r in 0..3 {
            assert!(((ei[r] - e0[r]) / h - a[(r, k)]).abs() < 1e-5, "A {r}{k}");
            assert!(((ej[r] - e0[r]) / h - b[(r, k)]).abs() < 1e-5, "B {r}{k}");
        }
    }
}

#[test]
fn a_square_loop_is_corrected_by_one_closure() {
    let truth = square_truth();
    let mut g = odometry_graph(&truth, 7, 0.02, 0.01, 0.005);
    let before = rmse(&g, &truth);
    g.add_edge(loop_edge(&truth, 40, 0)).unwrap();
    let report = g.optimize(&OptimizerConfig::default()).unwrap();
    let after = rmse(&g, &truth);
    assert!(report.converged);
    assert!(after < before / 3.0, "rmse {before} -> {after}");
    assert!(g.nodes()[40].distance(&truth[40]) < 0.05);
    assert_eq!(g.nodes()[0], truth[0]);
    assert!(
        report.edge_weights[40] > 0.5,
        "{:?}",
        report.edge_weights[40]
    );
}

#[test]
fn a_wrong_loop_edge_is_down_weighted() {
    let truth = square_truth();
    let mut good = odometry_graph(&truth, 3, 0.02, 0.01, 0.005);
    good.add_edge(loop_edge(&truth, 40, 0)).unwrap();
    let mut bad = good.clone();
    let mut plain = good.clone();
    good.optimize(&OptimizerConfig::default()).unwrap();
    // A wrong closure: node 25 claimed to be 1 m beside node 5 (they are ~7 m apart).
    let wrong = Edge {
        from: 5,
        to: 25,
        measurement: Pose2::new(0.0, 1.0, 0.0),
        information: info(0.02, 0.01),
        kind: EdgeKind::Loop,
    };
    let idx = bad.add_edge(wrong).unwrap();
    plain.add_edge(wrong).unwrap();
    let report = bad.optimize(&OptimizerConfig::default()).unwrap();
    assert!(
        report.edge_weights[idx] < 0.01,
        "{}",
        report.edge_weights[idx]
    );
    assert!(report.edge_weights[40] > 0.5);
    let robust_err = rmse(&bad, &truth);
    assert!(robust_err < rmse(&good, &truth) + 0.02, "{robust_err}");
    let plain_cfg = OptimizerConfig {
        loop_kernel: RobustKernel::None,
        ..OptimizerConfig::default()
    };
    plain.optimize(&plain_cfg).unwrap();
    assert!(
        rmse(&plain, &truth) > 5.0 * robust_err,
        "{}",
        rmse(&plain, &truth)
    );
}

#[test]
fn huber_reduces_the_pull_of_a_wrong_edge() {
    let truth = square_truth();
    let mut a = odometry_graph(&truth, 5, 0.02, 0.01, 0.005);
    a.add_edge(loop_edge(&truth, 40, 0)).unwrap();
    let wrong = Edge {
        from: 5,
        to: 25,
        measurement: Pose2::new(0.0, 1.0, 0.0),
        information: info(0.02, 0.01),
        kind: EdgeKind::Loop,
    };
    a.add_edge(wrong).unwrap();
    let mut b = a.clone();
    b.optimize(&OptimizerConfig {
        loop_kernel: RobustKernel::None,
        ..OptimizerConfig::default()
    })
    .unwrap();
    a.optimize(&OptimizerConfig {
        loop_kernel: RobustKernel::Huber { delta: 1.0 },
        ..OptimizerConfig::default()
    })
    .unwrap();
    assert!(rmse(&a, &truth) < rmse(&b, &truth));
}

/// A 1000-node walk on a 10 m grid of corridors that revisits places; loop edges every time a
/// pose comes within 0.3 m of a pose at least 50 steps older.
pub(crate) fn grid_world(seed: u64, n: usize) -> (Vec<Pose2>, PoseGraph) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut truth = vec![Pose2::identity()];
    while truth.len() < n {
        let last = *truth.last().unwrap();
        // Move 1 m forward; at grid crossings (every 5 m) maybe turn.
        let at_crossing = (last.x.round() as i64) % 5 == 0 && (last.y.round() as i64) % 5 == 0;
        let turn = if at_crossing {
            [
                0.0,
                std::f64::consts::FRAC_PI_2,
                -std::f64::consts::FRAC_PI_2,
            ][rng.random_range(0..3)]
        } else {
            0.0
        };
        let mut next = last.compose(&Pose2::new(0.0, 0.0, turn));
        let ahead = next.compose(&Pose2::new(1.0, 0.0, 0.0));
        if ahead.x.abs() > 20.5 || ahead.y.abs() > 20.5 {
            next = next.compose(&Pose2::new(0.0, 0.0, std::f64::consts::PI));
        }
        let mut step = next.compose(&Pose2::new(1.0, 0.0, 0.0));
        step.x = step.x.round();
        step.y = step.y.round();
        truth.push(step);
    }
    let mut g = odometry_graph(&truth, seed + 1, 0.05, 0.01, 0.0);
    for j in 0..n {
        for i in (0..j.saturating_sub(50)).step_by(7) {
            if truth[i].distance(&truth[j]) < 0.3 {
                g.add_edge(loop_edge(&truth, i, j)).unwrap();
            }
        }
    }
    (truth, g)
}

#[test]
fn a_thousand_node_graph_with_many_loops_solves() {
    let (truth, mut g) = grid_world(1, 1000);
    let loops = g
        .edges()
        .iter()
        .filter(|e| e.kind == EdgeKind::Loop)
        .count();
    assert!(loops > 100, "{loops}");
    let before = rmse(&g, &truth);
    let mut plain = g.clone();
    let report = g.optimize(&OptimizerConfig::default()).unwrap();
    let after = rmse(&g, &truth);
    assert!(after < before / 10.0, "{before} -> {after}");
    // Every loop is correct here, so the robust solution matches plain least squares.
    plain
        .optimize(&OptimizerConfig {
            loop_kernel: RobustKernel::None,
            ..OptimizerConfig::default()
        })
        .unwrap();
    assert!(
        (after - rmse(&plain, &truth)).abs() < 0.03,
        "{after} vs {}",
        rmse(&plain, &truth)
    );
    let rejected = g
        .edges()
        .iter()
        .zip(&report.edge_weights)
        .filter(|(e, w)| e.kind == EdgeKind::Loop && **w < 0.5)
        .count();
    assert!(
        rejected * 20 < loops,
        "{rejected} of {loops} loops down-weighted"
    );
    assert!(report.converged);
}

#[test]
fn bad_edges_and_disconnected_graphs_are_refused() {
    let mut g = PoseGraph::new();
    g.add_node(Pose2::identity()).unwrap();
    g.add_node(Pose2::new(1.0, 0.0, 0.0)).unwrap();
    g.add_node(Pose2::new(2.0, 0.0, 0.0)).unwrap();
    let e = Edge {
        from: 0,
        to: 1,
        measurement: Pose2::new(1.0, 0.0, 0.0),
        information: Matrix3::identity(),
        kind: EdgeKind::Odometry,
    };
    assert_eq!(
        g.add_edge(Edge { to: 5, ..e }),
        Err(PoseGraphError::UnknownNode(5))
    );
    assert_eq!(
        g.add_edge(Edge { to: 0, ..e }),
        Err(PoseGraphError::SelfLoop)
    );
    assert_eq!(
        g.add_edge(Edge {
            information: -Matrix3::identity(),
            ..e
        }),
        Err(PoseGraphError::BadInformation)
    );
    let mut skew = Matrix3::identity();
    skew[(0, 1)] = 0.5;
    assert_eq!(
        g.add_edge(Edge {
            information: skew,
            ..e
        }),
        Err(PoseGraphError::BadInformation)
    );
    g.add_edge(e).unwrap();
    assert_eq!(
        g.optimize(&OptimizerConfig::default()),
        Err(PoseGraphError::Singular)
    );
    assert!(
        g.add_node(Pose2 {
            x: f64::INFINITY,
            ..Pose2::identity()
        })
        .is_err()
    );
}
