use super::*;
use crate::geometry::wrap_angle;
use crate::slam::synthetic_room::{carmen_scans, random_room, scan_room};
use std::f64::consts::PI;

fn errors(a: &Pose2, b: &Pose2) -> (f64, f64) {
    (a.distance(b), wrap_angle(a.theta - b.theta).abs())
}

#[test]
fn recovers_the_relative_pose_in_random_rooms() {
    let cfg = ScanMatcherConfig::default();
    for seed in 0..6u64 {
        let p0 = Pose2::new(3.0, 2.5, 0.3 + seed as f64);
        let p1 = p0.compose(&Pose2::new(0.6, -0.3, 0.25));
        let room = random_room(seed, 8.0, 6.0, 10, &[p0, p1]);
        let beams = if seed % 2 == 0 { 541 } else { 181 };
        let fov = if beams == 541 { 1.5 * PI } else { PI };
        let s0 = scan_room(&room, &p0, beams, fov, 20.0, 0.01, seed * 7 + 1);
        let s1 = scan_room(&room, &p1, beams, fov, 20.0, 0.01, seed * 7 + 2);
        let truth = p0.between(&p1);
        // Odometry off by 0.5 m and 10°.
        let guess = truth.compose(&Pose2::new(0.35, -0.35, 10f64.to_radians()));
        let r = match_scans(
            &s0,
            &s1,
            &Pose2::identity(),
            &guess,
            &SearchWindow::new(0.8, 15f64.to_radians()),
            &cfg,
        )
        .unwrap();
        let (dt, dr) = errors(&r.pose, &truth);
        if std::env::var("DIKSLAM_DEBUG").is_ok() {
            let reference = ScanReference::from_scan(&s0, &Pose2::identity(), &cfg).unwrap();
            let q = scan_points(&s1, &Pose2::identity());
            let fromtruth = reference.refine_points(&q, &truth).unwrap();
            eprintln!(
                "seed {seed}: {dt:.4} m {:.3} deg score {:.3}, resp {:.3}; refine from truth {:?} score {:.3}",
                dr.to_degrees(),
                r.score,
                r.response,
                errors(&fromtruth.pose, &truth),
                fromtruth.score
            );
        }
        assert!(
            dt < 0.02 && dr < 0.5f64.to_radians(),
            "seed {seed}: {dt} m {} deg",
            dr.to_degrees()
        );
        assert!(r.score > 0.8, "seed {seed}: score {}", r.score);
        let cov = r.covariance().unwrap();
        assert!(cov[(0, 0)] > 0.0 && cov[(0, 0)].sqrt() < 0.05);
    }
}

#[test]
fn a_wrong_place_gets_a_low_score() {
    let cfg = ScanMatcherConfig::default();
    let p = Pose2::new(3.0, 2.5, 0.0);
    let a = random_room(11, 8.0, 6.0, 12, &[p]);
    let b = random_room(12, 5.0, 9.0, 12, &[p]);
    let sa = scan_room(&a, &p, 541, 1.5 * PI, 20.0, 0.01, 1);
    let sb = scan_room(&b, &p, 541, 1.5 * PI, 20.0, 0.01, 2);
    let r = match_scans(
        &sa,
        &sb,
        &Pose2::identity(),
        &Pose2::identity(),
        &SearchWindow::new(1.0, 20f64.to_radians()),
        &cfg,
    )
    .unwrap();
    assert!(r.score < 0.5, "score {}", r.score);
    let same = match_scans(
        &sa,
        &scan_room(&a, &p, 541, 1.5 * PI, 20.0, 0.01, 3),
        &Pose2::identity(),
        &Pose2::identity(),
        &SearchWindow::new(1.0, 20f64.to_radians()),
        &cfg,
    )
    .unwrap();
    assert!(
        same.score > 0.9 && same.score > r.score + 0.4,
        "{}",
        same.score
    );
}

#[test]
fn a_corridor_is_uncertain_along_its_axis() {
    // Two long parallel walls: x along the corridor is unconstrained except by the far ends.
    let walls = vec![([-30.0, -1.0], [30.0, -1.0]), ([-30.0, 1.0], [30.0, 1.0])];
    let p = Pose2::new(0.0, 0.0, 0.0);
    let s = scan_room(&walls, &p, 181, PI, 10.0, 0.005, 1);
    let permissive = ScanMatcherConfig {
        min_constraint_ratio: 0.0,
        ..ScanMatcherConfig::default()
    };
    let reference = ScanReference::from_scan(&s, &Pose2::identity(), &permissive).unwrap();
    let q = scan_points(
        &scan_room(&walls, &p, 181, PI, 10.0, 0.005, 2),
        &Pose2::identity(),
    );
    let guess = Pose2::new(0.0, 0.05, 0.01);
    let r = reference.refine_points(&q, &guess).unwrap();
    assert!(
        r.pose.y.abs() < 0.01 && r.pose.theta.abs() < 0.005,
        "{:?}",
        r.pose
    );
    let info = r.information;
    assert!(info[(1, 1)] > 100.0 * info[(0, 0)].max(1e-9), "{info}");
    assert!(r.constraint_ratio() < 0.01, "{}", r.constraint_ratio());
    // With the default floor the free axis makes the match refused, not slid.
    let strict =
        ScanReference::from_scan(&s, &Pose2::identity(), &ScanMatcherConfig::default()).unwrap();
    assert!(matches!(
        strict.refine_points(&q, &guess),
        Err(MatchError::Unconstrained { .. })
    ));
}

#[test]
fn a_lone_wall_corrects_heading_and_distance_and_holds_the_guess_along_it() {
    // A depth camera's 60° view of one long wall: across it and the heading are pinned, along
    // it nothing is, so that coordinate must stay where the guess put it.
    let walls = vec![([-20.0, 1.5], [20.0, 1.5])];
    let view = |p: &Pose2, seed| scan_room(&walls, p, 121, PI / 3.0, 4.0, 0.005, seed);
    let p0 = Pose2::new(0.0, 0.0, 1.2);
    let truth = Pose2::new(0.1, 0.0, 1.2);
    let cfg = ScanMatcherConfig::default();
    let reference = ScanReference::from_scan(&view(&p0, 1), &Pose2::identity(), &cfg).unwrap();
    // Scan points are in the query's frame; the reference's frame is p0's.
    let q = scan_points(&view(&truth, 2), &Pose2::identity());
    let truth_rel = p0.between(&truth);
    let guess = truth_rel.compose(&Pose2::new(0.15, 0.05, 1f64.to_radians()));
    assert!(matches!(
        reference.refine_points(&q, &guess),
        Err(MatchError::Unconstrained { .. })
    ));
    let r = reference.refine_points_holding_weak(&q, &guess).unwrap();
    // The wall's direction in p0's frame, and the distance from it.
    let along = (-p0.theta).sin_cos();
    let (u, v) = (along.1, along.0);
    let project = |p: &Pose2| (p.x * u + p.y * v, -p.x * v + p.y * u);
    let (got_along, got_across) = project(&r.pose);
    let (guess_along, _) = project(&guess);
    let (_, truth_across) = project(&truth_rel);
    assert!(
        (got_along - guess_along).abs() < 0.01,
        "slid {got_along} from {guess_along}"
    );
    assert!(
        (got_across - truth_across).abs() < 0.01,
        "{got_across} vs {truth_across}"
    );
    let dtheta = wrap_angle(r.pose.theta - truth_rel.theta).abs();
    assert!(dtheta < 0.2f64.to_radians(), "{} deg", dtheta.to_degrees());
}

#[test]
fn an_anchored_match_of_a_lone_wall_takes_the_anchor_along_it_and_the_scan_across_it() {
    // A wall seen head-on from 1.1 m, searched from 0.2 m and 8° off: the search slides
    // anywhere along the wall, so the anchor (where a recognised keyframe stands) decides there.
    // The reference is the view from the origin, so its frame is the map's.
    let walls = vec![([1.5, -20.0], [1.5, 20.0])];
    let view = |p: &Pose2, seed| scan_room(&walls, p, 121, PI / 3.0, 4.0, 0.005, seed);
    let cfg = ScanMatcherConfig::default();
    let reference =
        ScanReference::from_scan(&view(&Pose2::identity(), 1), &Pose2::identity(), &cfg).unwrap();
    let truth = Pose2::new(0.4, 0.3, 0.05);
    let q = scan_points(&view(&truth, 2), &Pose2::identity());
    let guess = Pose2::new(0.2, 0.0, -0.09);
    let window = SearchWindow::new(1.0, 15f64.to_radians());
    assert!(matches!(
        reference.match_points(&q, &guess, &window),
        Err(MatchError::Unconstrained { .. })
    ));
    let anchor = Pose2::new(-0.6, 0.25, 0.0);
    let r = reference
        .match_points_anchored(&q, &guess, &window, &anchor)
        .unwrap();
    assert!((r.pose.y - anchor.y).abs() < 0.01, "along {}", r.pose.y);
    assert!((r.pose.x - truth.x).abs() < 0.01, "across {}", r.pose.x);
    let dtheta = wrap_angle(r.pose.theta - truth.theta).abs();
    assert!(dtheta < 0.3f64.to_radians(), "{} deg", dtheta.to_degrees());
    assert!(r.score > 0.9, "{}", r.score);
    // A view that pins everything is matched as without an anchor.
    let room = vec![
        ([-3.0, -2.0], [3.0, -2.0]),
        ([3.0, -2.0], [3.0, 2.0]),
        ([3.0, 2.0], [-3.0, 2.0]),
        ([-3.0, 2.0], [-3.0, -2.0]),
    ];
    let s = scan_room(&room, &Pose2::identity(), 361, 1.5 * PI, 10.0, 0.005, 1);
    let inside = ScanReference::from_scan(&s, &Pose2::identity(), &cfg).unwrap();
    let q = scan_points(
        &scan_room(
            &room,
            &Pose2::new(0.2, 0.1, 0.05),
            361,
            1.5 * PI,
            10.0,
            0.005,
            2,
        ),
        &Pose2::identity(),
    );
    let plain = inside
        .match_points(&q, &Pose2::identity(), &window)
        .unwrap();
    let anchored = inside
        .match_points_anchored(&q, &Pose2::identity(), &window, &anchor)
        .unwrap();
    assert_eq!(plain, anchored);
}

#[test]
fn a_room_pins_every_direction() {
    // A 6 × 4 m room seen from inside: both axes and the heading are held.
    let walls = vec![
        ([-3.0, -2.0], [3.0, -2.0]),
        ([3.0, -2.0], [3.0, 2.0]),
        ([3.0, 2.0], [-3.0, 2.0]),
        ([-3.0, 2.0], [-3.0, -2.0]),
    ];
    let p = Pose2::new(0.5, 0.3, 0.2);
    let cfg = ScanMatcherConfig::default();
    let s = scan_room(&walls, &p, 361, 1.5 * PI, 10.0, 0.005, 1);
    let reference = ScanReference::from_scan(&s, &Pose2::identity(), &cfg).unwrap();
    let q = scan_points(
        &scan_room(&walls, &p, 361, 1.5 * PI, 10.0, 0.005, 2),
        &Pose2::identity(),
    );
    let r = reference
        .refine_points(&q, &Pose2::new(0.03, -0.02, 0.01))
        .unwrap();
    assert!(r.constraint_ratio() > 0.1, "{}", r.constraint_ratio());
    assert!(r.lever_m > 1.0 && r.lever_m < 4.0, "{}", r.lever_m);
}

#[test]
fn bad_inputs_are_refused() {
    let cfg = ScanMatcherConfig::default();
    assert_eq!(
        ScanReference::new(&[], &cfg).unwrap_err(),
        MatchError::EmptyReference
    );
    let bad = ScanMatcherConfig {
        resolution_m: 0.0,
        ..cfg
    };
    assert!(matches!(
        ScanReference::new(&[[0.0, 0.0]], &bad),
        Err(MatchError::InvalidConfig(_))
    ));
    let far = ScanReference::new(&[[0.0, 0.0], [1e6, 1e6]], &cfg).unwrap_err();
    assert!(matches!(far, MatchError::ReferenceTooLarge { .. }));
    let r = ScanReference::new(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], &cfg).unwrap();
    let w = SearchWindow::new(0.5, 0.1);
    assert_eq!(
        r.match_points(&[], &Pose2::identity(), &w).unwrap_err(),
        MatchError::EmptyQuery
    );
    let nan = Pose2 {
        x: f64::NAN,
        ..Pose2::identity()
    };
    assert_eq!(
        r.match_points(&[[0.0, 0.0]], &nan, &w).unwrap_err(),
        MatchError::InvalidGuess
    );
}

#[test]
fn converges_on_real_carmen_pairs_with_1m_20deg_odometry_error() {
    let cfg = ScanMatcherConfig::default();
    let window = SearchWindow::new(1.2, 25f64.to_radians());
    let offsets = [
        Pose2::new(0.7, 0.7, 20f64.to_radians()),
        Pose2::new(-1.0, 0.0, -20f64.to_radians()),
        Pose2::new(0.0, -1.0, 20f64.to_radians()),
        Pose2::new(-0.7, 0.7, -20f64.to_radians()),
    ];
    for (log, stride) in [
        ("intel-corrected.log.gz", 31),
        ("csail-corrected.log.gz", 13),
    ] {
        let scans = carmen_scans(log);
        let mut errs = Vec::new();
        // A pair seen down a featureless corridor may be refused as unconstrained; that is an
        // honest "cannot tell", not a wrong answer, as long as it stays rare.
        let mut refused = 0usize;
        for (j, k) in (1..scans.len()).step_by(stride).enumerate() {
            let (p0, s0) = &scans[k - 1];
            let (p1, s1) = &scans[k];
            let truth = p0.between(p1);
            let guess = truth.compose(&offsets[j % offsets.len()]);
            let r = match match_scans(s0, s1, &Pose2::identity(), &guess, &window, &cfg) {
                Ok(r) => r,
                Err(MatchError::Unconstrained { .. }) => {
                    refused += 1;
                    continue;
                }
                Err(e) => panic!("{log} {k}: {e}"),
            };
            let (dt, dr) = errors(&r.pose, &truth);
            if std::env::var("DIKSLAM_DEBUG").is_ok() {
                eprintln!(
                    "{log} {k}: {dt:.3} m {:.2} deg score {:.2}",
                    dr.to_degrees(),
                    r.score
                );
            }
            errs.push((dt, dr.to_degrees()));
        }
        // The reference is itself a SLAM estimate, so "agrees" is 0.1 m / 2.5°.
        let ok = errs.iter().filter(|e| e.0 < 0.1 && e.1 < 2.5).count();
        let mut dts: Vec<f64> = errs.iter().map(|e| e.0).collect();
        dts.sort_by(f64::total_cmp);
        let median = dts[dts.len() / 2];
        assert!(
            ok as f64 >= 0.9 * errs.len() as f64 && median < 0.04,
            "{log}: {ok}/{} within 0.1 m / 2.5°, median {median:.3} m",
            errs.len()
        );
        assert!(refused * 10 <= errs.len(), "{log}: {refused} refused");
    }
}

#[test]
fn displacement_counts_the_turn_by_its_lever() {
    let from = Pose2::new(1.0, 1.0, 0.5);
    let at = |pose: Pose2| MatchResult {
        pose,
        score: 1.0,
        points: 10,
        response: 1.0,
        information: nalgebra::Matrix3::identity(),
        lever_m: 2.0,
    };
    let slid = at(Pose2::new(1.3, 1.4, 0.5)).displacement_m(&from);
    assert!((slid - 0.5).abs() < 1e-9, "{slid}");
    // Turned round in place: its points move metres.
    let turned = at(Pose2::new(1.0, 1.0, 0.5 + PI)).displacement_m(&from);
    assert!((turned - 2.0 * PI).abs() < 1e-9, "{turned}");
}
