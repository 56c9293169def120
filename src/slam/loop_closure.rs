//! Loop closure, beyond the thesis: each new keyframe is matched against older keyframes that
//! are near it (by pose) or alike it (by scan descriptor); a verified match becomes a robust edge
//! of the SE(2) pose graph over the keyframes, whose optimisation moves every keyframe.

use super::config::KeyframeConfig;
use super::keyframes::Keyframe;
use super::place_recognition::{
    Candidate, PlaceIndex, looks_alike, neighbourhood, neighbourhood_reference,
};
use super::pose_graph::{Edge, EdgeKind, OptimizerConfig, PoseGraph, PoseGraphError, rotation};
use super::scan_matcher::{
    MatchResult, ScanMatcherConfig, ScanReference, SearchWindow, is_narrow, scan_points,
};
use crate::geometry::Pose2;
use nalgebra::Matrix3;
use std::collections::HashMap;
use std::sync::Arc;

/// Keyframes nearest by ring key whose full descriptors are compared in a loop search.
const DESCRIPTOR_SHORTLIST: usize = 100;

/// Keyframes either side of a candidate whose points form its verification reference.
const VERIFY_NEIGHBOURS: usize = 2;

/// Verification references kept between searches.
const REFERENCE_CACHE: usize = 16;

/// A verification reference and the keyframe poses it was built from.
#[derive(Debug, Clone)]
struct CachedReference {
    lo: usize,
    /// Pose and stamp of each keyframe the reference was built from.
    poses: Vec<(Pose2, f64)>,
    reference: Arc<ScanReference>,
}

impl CachedReference {
    /// Whether `keyframes` (from `lo` on) are the ones, at the poses, it was built from.
    fn fits(&self, keyframes: &[Keyframe]) -> bool {
        keyframes.len() == self.poses.len()
            && keyframes
                .iter()
                .zip(&self.poses)
                .all(|(k, p)| k.pose == p.0 && k.stamp == p.1)
    }
}

/// A verified loop: keyframe `to` (the new one) seen from keyframe `from`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closure {
    pub from: usize,
    pub to: usize,
    /// `to`'s base pose in the map frame, as the match found it.
    pub pose: Pose2,
    /// Fraction of `to`'s beams explained by `from`'s neighbourhood at that pose.
    pub score: f64,
    /// The match's information about `pose` (map frame), for a narrow view. A lidar's full view
    /// pins every direction; its match's covariance, added, cost edmonton 0.182 → 0.248 m.
    pub match_information: Option<Matrix3<f64>>,
}

/// The pose graph over the keyframes and the path length travelled up to each.
#[derive(Debug, Clone, Default)]
pub struct LoopCloser {
    graph: PoseGraph,
    path_m: Vec<f64>,
    /// The graph's edges as neighbour lists, for hop distances.
    adjacency: Vec<Vec<usize>>,
    /// Recent verification references, reused while their keyframes have not moved.
    references: Vec<CachedReference>,
}

/// Information of a front-end link over `d`: σ grows with the distance and the turn.
fn link_information(d: &Pose2) -> Matrix3<f64> {
    let dist = d.x.hypot(d.y);
    let s_xy = 0.02 + 0.03 * dist;
    let s_th = 0.3f64.to_radians() + 0.03 * d.theta.abs();
    Matrix3::from_diagonal(&nalgebra::Vector3::new(
        1.0 / (s_xy * s_xy),
        1.0 / (s_xy * s_xy),
        1.0 / (s_th * s_th),
    ))
}

/// Information of a verified loop edge: σ 5 cm and 1°, plus the match's own uncertainty where
/// given (`match_information`, map frame) turned into `from`'s frame, so that a narrow view of
/// one wall pulls the graph across the wall and hardly along it.
fn loop_information(from: &Pose2, match_information: Option<&Matrix3<f64>>) -> Matrix3<f64> {
    let s_th = 1f64.to_radians();
    let base = Matrix3::from_diagonal(&nalgebra::Vector3::new(
        0.05 * 0.05,
        0.05 * 0.05,
        s_th * s_th,
    ));
    let to_from = rotation(from.theta).transpose();
    let matched = match_information
        .and_then(|i| i.try_inverse())
        .map_or_else(Matrix3::zeros, |cov| to_from * cov * to_from.transpose());
    (base + matched)
        .try_inverse()
        .unwrap_or_else(|| base.try_inverse().unwrap_or_else(Matrix3::identity))
}

impl LoopCloser {
    pub fn new() -> Self {
        Self::default()
    }

    fn link(&mut self, a: usize, b: usize) {
        let n = a.max(b) + 1;
        if self.adjacency.len() < n {
            self.adjacency.resize(n, Vec::new());
        }
        self.adjacency[a].push(b);
        self.adjacency[b].push(a);
    }

    /// Hop distance from keyframe `k` of every keyframe at most `max_hops` edges away.
    pub fn within_hops(&self, k: usize, max_hops: usize) -> HashMap<usize, usize> {
        let mut hops = HashMap::from([(k, 0)]);
        let mut frontier = vec![k];
        for h in 1..=max_hops {
            let mut next = Vec::new();
            for n in frontier {
                for &m in self.adjacency.get(n).map_or(&[][..], Vec::as_slice) {
                    if let std::collections::hash_map::Entry::Vacant(e) = hops.entry(m) {
                        e.insert(h);
                        next.push(m);
                    }
                }
            }
            frontier = next;
        }
        hops
    }

    /// Number of keyframes in the graph.
    pub fn len(&self) -> usize {
        self.graph.nodes().len()
    }

    pub fn is_empty(&self) -> bool {
        self.graph.nodes().is_empty()
    }

    /// Adds the newest keyframe of `keyframes`, linked to keyframe `link` by the front end's
    /// relative pose (a keyframe without a link only makes sense as the first one).
    pub fn add_keyframe(
        &mut self,
        keyframes: &[Keyframe],
        link: Option<usize>,
    ) -> Result<(), PoseGraphError> {
        let Some(new) = keyframes.last() else {
            return Ok(());
        };
        let index = self.graph.add_node(new.pose)?;
        let mut path = 0.0;
        if let Some(from) = link.and_then(|l| keyframes.get(l))
            && from.id != index
        {
            let d = from.pose.between(&new.pose);
            self.graph.add_edge(Edge {
                from: from.id,
                to: index,
                measurement: d,
                information: link_information(&d),
                kind: EdgeKind::Odometry,
            })?;
            self.link(from.id, index);
            path = self.path_m.get(from.id).copied().unwrap_or(0.0) + d.x.hypot(d.y);
        }
        self.path_m.push(path);
        Ok(())
    }

    /// How far the newest keyframe may have drifted relative to keyframe `j`: 1 m plus 5 % of
    /// the path between them, at most 8 m. A loop correction must lie within it; beyond, the
    /// robot was carried.
    pub fn drift_allowance_m(&self, j: usize) -> f64 {
        let newest = self.path_m.last().copied().unwrap_or(0.0);
        (1.0 + 0.05 * (newest - self.path_m.get(j).copied().unwrap_or(0.0))).min(8.0)
    }

    /// Adds a fixed-strength link between two keyframes whose relative pose is known exactly
    /// (e.g. consecutive keyframes of a stored map).
    pub fn add_link(&mut self, from: usize, to: usize, d: Pose2) -> Result<(), PoseGraphError> {
        self.graph.add_edge(Edge {
            from,
            to,
            measurement: d,
            information: Matrix3::from_diagonal_element(1e6),
            kind: EdgeKind::Odometry,
        })?;
        self.link(from, to);
        Ok(())
    }

    /// The reference of the keyframes within [`VERIFY_NEIGHBOURS`] of `centre`, from the cache
    /// while those keyframes keep the poses it was built from.
    fn reference(
        &mut self,
        keyframes: &[Keyframe],
        centre: usize,
        cfg: &ScanMatcherConfig,
    ) -> Option<Arc<ScanReference>> {
        let range = neighbourhood(centre, VERIFY_NEIGHBOURS, keyframes.len());
        let lo = range.start;
        let ks = keyframes.get(range.clone())?;
        if let Some(c) = self.references.iter().find(|c| c.lo == lo && c.fits(ks)) {
            return Some(Arc::clone(&c.reference));
        }
        let reference = Arc::new(neighbourhood_reference(keyframes, range, cfg)?);
        if self.references.len() >= REFERENCE_CACHE {
            self.references.remove(0);
        }
        self.references.push(CachedReference {
            lo,
            poses: ks.iter().map(|k| (k.pose, k.stamp)).collect(),
            reference: Arc::clone(&reference),
        });
        Some(reference)
    }

    /// Matches `query` against the neighbourhood of keyframe `centre`, as
    /// [`super::place_recognition::verify`] does, with a cached reference.
    fn verify(
        &mut self,
        keyframes: &[Keyframe],
        centre: usize,
        query: &[[f64; 2]],
        guess: &Pose2,
        window: &SearchWindow,
        cfg: &ScanMatcherConfig,
    ) -> Option<MatchResult> {
        self.reference(keyframes, centre, cfg)?
            .match_points(query, guess, window)
            .ok()
    }

    /// Looks for a loop for the newest keyframe: older keyframes (at least `min_gap` back, and
    /// more than `min_hops` graph edges away) within a radius that grows with the path since
    /// them, and the nearest by descriptor; each is verified by matching against its
    /// neighbourhood. The best verified one wins; candidates found by descriptor are only
    /// verified when no nearby one verifies.
    pub fn search(
        &mut self,
        keyframes: &[Keyframe],
        index: &PlaceIndex,
        cfg: &KeyframeConfig,
        matcher: &ScanMatcherConfig,
    ) -> Option<Closure> {
        // Stale references (keyframes moved since) can never be hit again.
        self.references.retain(|c| {
            keyframes
                .get(c.lo..c.lo + c.poses.len())
                .is_some_and(|ks| c.fits(ks))
        });
        let k = keyframes.len().checked_sub(1)?;
        let newest = &keyframes[k];
        let limit = k.checked_sub(cfg.loop_min_gap)?;
        let path_k = self.path_m.get(k).copied().unwrap_or(0.0);
        let radius = |j: usize| self.drift_allowance_m(j);
        // Only keyframes at least 10 m of path back: nearer ones are the local map's business.
        let linked = self.within_hops(k, cfg.loop_min_hops);
        let old_enough = |j: usize| {
            path_k - self.path_m.get(j).copied().unwrap_or(0.0) > 10.0 && !linked.contains_key(&j)
        };
        let mut near: Vec<(f64, usize)> = (0..limit)
            .filter(|&j| old_enough(j))
            .map(|j| (keyframes[j].pose.distance(&newest.pose), j))
            .filter(|&(d, j)| d < radius(j))
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut tries: Vec<(Candidate, SearchWindow, f64)> = Vec::new();
        for (_, j) in near {
            if tries.len() == 2 {
                break;
            }
            if tries.iter().all(|t| t.0.keyframe.abs_diff(j) > 4) {
                let w = radius(j).min(2.0);
                tries.push((
                    Candidate {
                        keyframe: j,
                        guess: newest.pose,
                        distance: 0.0,
                    },
                    SearchWindow::new(w, 20f64.to_radians()),
                    cfg.verify_min_score,
                ));
            }
        }
        let query = scan_points(&newest.scan, &newest.sensor_mount);
        // A narrow view's match pins little (a wall seen head-on slides along it; a corridor
        // seen turned round fits as well): where both sides have images, they must agree too.
        let narrow_image = newest
            .signature
            .as_ref()
            .filter(|_| is_narrow(&newest.scan));
        let image_agrees = |j: usize| {
            let Some(sig) = narrow_image else {
                return true;
            };
            let mut seen = keyframes[neighbourhood(j, VERIFY_NEIGHBOURS, keyframes.len())]
                .iter()
                .filter(|kf| kf.signature.as_ref().is_some_and(|s| s.comparable(sig)))
                .peekable();
            seen.peek().is_none() || seen.any(|kf| looks_alike(kf, sig, cfg.loop_signature_min_sim))
        };
        tries.retain(|t| image_agrees(t.0.keyframe));
        let allowed: Vec<bool> = (0..limit).map(old_enough).collect();
        if let Some(c) = self.best_verified(keyframes, k, &query, &tries, matcher) {
            return Some(c);
        }
        // Only now rank by descriptor: the index runs parallel to the keyframes, so it already
        // holds the newest one's.
        let by_descriptor = index.descriptor(k).map_or_else(Vec::new, |d| {
            index.rank_shortlisted(
                keyframes,
                d,
                |j| allowed.get(j).copied().unwrap_or(false),
                1,
                DESCRIPTOR_SHORTLIST,
            )
        });
        let mut by_appearance = Vec::new();
        for c in by_descriptor {
            if tries.iter().all(|t| t.0.keyframe.abs_diff(c.keyframe) > 4)
                && image_agrees(c.keyframe)
            {
                // A place found by appearance alone must explain more of the scan.
                by_appearance.push((
                    c,
                    SearchWindow::new(1.5, 25f64.to_radians()),
                    (cfg.verify_min_score + 0.1).min(0.95),
                ));
            }
        }
        self.best_verified(keyframes, k, &query, &by_appearance, matcher)
    }

    /// The best-scoring of `tries` (candidate, window, least score) that verifies as a loop
    /// for keyframe `k`, whose base-frame points are `query`.
    fn best_verified(
        &mut self,
        keyframes: &[Keyframe],
        k: usize,
        query: &[[f64; 2]],
        tries: &[(Candidate, SearchWindow, f64)],
        matcher: &ScanMatcherConfig,
    ) -> Option<Closure> {
        let newest = keyframes.get(k)?;
        let mut best: Option<Closure> = None;
        for (c, window, min_score) in tries {
            let Some(m) = self.verify(keyframes, c.keyframe, query, &c.guess, window, matcher)
            else {
                continue;
            };
            // The correction must be one the drift since keyframe j can explain: a turn moves
            // the scan's points too (by its lever), so a turned-round view of a symmetric place
            // is no loop, however close.
            let plausible = m.displacement_m(&newest.pose) < self.drift_allowance_m(c.keyframe);
            if m.score >= *min_score && plausible {
                let closure = Closure {
                    from: c.keyframe,
                    to: k,
                    pose: m.pose,
                    score: m.score,
                    match_information: is_narrow(&newest.scan).then_some(m.information),
                };
                let better = best.is_none_or(|b| {
                    closure
                        .score
                        .total_cmp(&b.score)
                        .then(b.from.cmp(&closure.from))
                        .is_gt()
                });
                if better {
                    best = Some(closure);
                }
            }
        }
        best
    }

    /// Adds a verified closure as a loop edge.
    pub fn add_closure(
        &mut self,
        keyframes: &[Keyframe],
        c: &Closure,
    ) -> Result<(), PoseGraphError> {
        let from = keyframes
            .get(c.from)
            .ok_or(PoseGraphError::UnknownNode(c.from))?;
        self.graph.add_edge(Edge {
            from: c.from,
            to: c.to,
            measurement: from.pose.between(&c.pose),
            information: loop_information(&from.pose, c.match_information.as_ref()),
            kind: EdgeKind::Loop,
        })?;
        self.link(c.from, c.to);
        Ok(())
    }

    /// Optimises the graph and writes the poses back into `keyframes`.
    pub fn optimise(&mut self, keyframes: &mut [Keyframe]) -> Result<(), PoseGraphError> {
        for (i, k) in keyframes.iter().enumerate().take(self.len()) {
            self.graph.set_node(i, k.pose)?;
        }
        self.graph.optimize(&OptimizerConfig::default())?;
        for (k, p) in keyframes.iter_mut().zip(self.graph.nodes()) {
            k.pose = *p;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kf(id: usize, pose: Pose2) -> Keyframe {
        let ranges = vec![2.0f32; 90];
        Keyframe {
            id,
            stamp: id as f64,
            pose,
            scan: crate::sensors::Scan::new(
                0.0,
                89f64.to_radians(),
                1f64.to_radians(),
                0.05,
                20.0,
                &ranges,
            )
            .unwrap(),
            sensor_mount: Pose2::identity(),
            signature: None,
        }
    }

    #[test]
    fn a_loop_edge_is_weak_where_its_match_is() {
        let plain = loop_information(&Pose2::identity(), None);
        assert!((plain[(0, 0)] - 400.0).abs() < 1e-9 && (plain[(1, 1)] - 400.0).abs() < 1e-9);
        // A match that pins the map's y and θ well but its x only to 0.5 m (one wall along x),
        // seen from a keyframe turned 90°: along the wall is the keyframe's y.
        let weak_x = Matrix3::from_diagonal(&nalgebra::Vector3::new(4.0, 1e6, 1e8));
        let from = Pose2::new(3.0, 1.0, std::f64::consts::FRAC_PI_2);
        let info = loop_information(&from, Some(&weak_x));
        let cov = info.try_inverse().unwrap();
        assert!(
            (cov[(1, 1)] - (0.05f64.powi(2) + 0.25)).abs() < 1e-6,
            "{cov}"
        );
        assert!(
            (cov[(0, 0)] - (0.05f64.powi(2) + 1e-6)).abs() < 1e-6,
            "{cov}"
        );
        // A match that pins every direction to a millimetre leaves the edge as it was.
        let sharp = Matrix3::from_diagonal(&nalgebra::Vector3::new(1e6, 1e6, 1e8));
        let info = loop_information(&from, Some(&sharp));
        assert!((info[(0, 0)] / plain[(0, 0)] - 1.0).abs() < 0.01, "{info}");
    }

    #[test]
    fn hop_distances_run_through_loop_edges() {
        let mut kfs = Vec::new();
        let mut lc = LoopCloser::new();
        for i in 0..40 {
            kfs.push(kf(i, Pose2::new(i as f64, 0.0, 0.0)));
            lc.add_keyframe(&kfs, i.checked_sub(1)).unwrap();
        }
        assert!(!lc.within_hops(39, 10).contains_key(&3));
        let c = Closure {
            from: 2,
            to: 36,
            pose: kfs[36].pose,
            score: 1.0,
            match_information: None,
        };
        lc.add_closure(&kfs, &c).unwrap();
        let hops = lc.within_hops(39, 10);
        // 39 → 36 is three hops, the loop edge a fourth, then one more to 3.
        assert_eq!(hops.get(&2), Some(&4));
        assert_eq!(hops.get(&3), Some(&5));
        assert_eq!(hops.get(&29), Some(&10));
        assert!(!hops.contains_key(&28));
    }

    #[test]
    fn a_keyframe_already_closed_onto_its_place_is_not_searched_again() {
        // Two passes along the same cluttered 22 m hall; the second at the first's poses.
        use crate::slam::synthetic_room::{random_room, scan_room};
        let pose = |id: usize| Pose2::new(1.0 + (id % 40) as f64 * 0.5, 2.0, 0.0);
        let path: Vec<Pose2> = (0..40).map(pose).collect();
        let hall = random_room(5, 22.0, 4.0, 20, &path);
        let wall = |id: usize| Keyframe {
            scan: scan_room(
                &hall,
                &pose(id),
                360,
                2.0 * std::f64::consts::PI,
                20.0,
                0.0,
                1,
            ),
            ..kf(id, pose(id))
        };
        let mut kfs = Vec::new();
        let mut lc = LoopCloser::new();
        for i in 0..80 {
            kfs.push(wall(i));
            lc.add_keyframe(&kfs, i.checked_sub(1)).unwrap();
        }
        let cfg = KeyframeConfig {
            loop_min_hops: 10,
            ..KeyframeConfig::default()
        };
        let matcher = ScanMatcherConfig::default();
        let index = PlaceIndex::build(&kfs);
        // Without an earlier closure, keyframe 79 closes onto its first visit.
        let first = lc.search(&kfs, &index, &cfg, &matcher).unwrap();
        assert!(first.from.abs_diff(39) <= 3, "{first:?}");
        // Keyframe 78 closed onto keyframe 38: 79 is then three hops from 39, four from 40.
        let mut closed = LoopCloser::new();
        for i in 0..80 {
            closed.add_keyframe(&kfs[..=i], i.checked_sub(1)).unwrap();
            if i == 78 {
                let c = Closure {
                    from: 38,
                    to: 78,
                    pose: kfs[78].pose,
                    score: 1.0,
                    match_information: None,
                };
                closed.add_closure(&kfs, &c).unwrap();
            }
        }
        let again = closed.search(&kfs, &index, &cfg, &matcher);
        assert!(again.is_none_or(|c| c.from.abs_diff(39) > 8), "{again:?}");
    }

    #[test]
    fn a_depth_cameras_loop_needs_the_image_to_agree() {
        // Two passes along a cluttered hall with a 60° view turned towards one wall; the second
        // at the first's poses.
        use crate::slam::synthetic_room::{random_room, scan_room};
        use crate::vision::signature::{Signature, SignatureConfig, sim_abs};
        use rand::{Rng, SeedableRng};
        let pose = |id: usize| Pose2::new(1.0 + (id % 40) as f64 * 0.5, 2.0, 0.6);
        let path: Vec<Pose2> = (0..40).map(pose).collect();
        let hall = random_room(5, 22.0, 4.0, 40, &path);
        // A random colour mosaic per place, of `tile`-pixel tiles: a place seen again in the
        // same light shows the same mosaic, in another light four large tiles.
        let picture = |place: usize, tile: u32| {
            let mut rng =
                rand_chacha::ChaCha8Rng::seed_from_u64((place as u64) << 8 | u64::from(tile));
            let cols = 128 / tile;
            let tiles: Vec<[u8; 3]> = (0..cols * 96u32.div_ceil(tile))
                .map(|_| rng.random())
                .collect();
            let img = crate::sensors::RgbImage::from_fn(128, 96, |u, v| {
                image::Rgb(tiles[(v / tile * cols + u / tile) as usize])
            });
            Signature::from_image(&img, &SignatureConfig::default())
        };
        let passes = |second_tile: u32| {
            (0..80)
                .map(|id| Keyframe {
                    scan: scan_room(&hall, &pose(id), 61, 60f64.to_radians(), 6.0, 0.0, 1),
                    signature: Some(picture(id % 40, if id < 40 { 16 } else { second_tile })),
                    ..kf(id, pose(id))
                })
                .collect::<Vec<_>>()
        };
        let search = |kfs: &[Keyframe], min_sim: f64| {
            let mut lc = LoopCloser::new();
            for i in 0..kfs.len() {
                lc.add_keyframe(&kfs[..=i], i.checked_sub(1)).unwrap();
            }
            let cfg = KeyframeConfig {
                loop_signature_min_sim: min_sim,
                ..KeyframeConfig::default()
            };
            lc.search(
                kfs,
                &PlaceIndex::build(kfs),
                &cfg,
                &ScanMatcherConfig::default(),
            )
        };
        // The gate sits between the two lights' similarity and the same light's (1000).
        let other = passes(64);
        let across = (34..=44)
            .map(|j| {
                sim_abs(
                    other[j].signature.as_ref().unwrap(),
                    other[79].signature.as_ref().unwrap(),
                )
            })
            .fold(0.0, f64::max);
        assert!(across < 900.0, "{across}");
        let gate = (across + 1000.0) / 2.0;
        let same = passes(16);
        assert!(is_narrow(&same[79].scan));
        let found = search(&same[..], gate).unwrap();
        assert!(
            found.from < 40 && found.pose.distance(&same[79].pose) < 0.05,
            "{found:?}"
        );
        // The same hall in another light: the scans fit as well, but the images do not.
        assert_eq!(search(&other[..], gate), None);
        assert!(search(&other[..], 0.0).is_some());
        // Without images of the first pass there is nothing to compare: the scans decide.
        let unseen: Vec<Keyframe> = other
            .iter()
            .map(|k| Keyframe {
                signature: k.signature.clone().filter(|_| k.id >= 40),
                ..k.clone()
            })
            .collect();
        assert!(search(&unseen[..], gate).is_some());
        // A lidar's view needs no image: wide scans close the loop in either light.
        let wide: Vec<Keyframe> = other
            .iter()
            .map(|k| Keyframe {
                scan: scan_room(
                    &hall,
                    &k.pose,
                    360,
                    2.0 * std::f64::consts::PI,
                    20.0,
                    0.0,
                    1,
                ),
                ..k.clone()
            })
            .collect();
        assert!(search(&wide[..], gate).is_some());
    }

    #[test]
    fn a_closure_pulls_a_drifted_square_back_together() {
        // A 4 m square walked in 16 steps whose front-end links turn 2° too little each.
        let mut kfs = Vec::new();
        let mut lc = LoopCloser::new();
        let mut est = Pose2::identity();
        for i in 0..=16 {
            if i > 0 {
                let turn = if i % 4 == 0 {
                    std::f64::consts::FRAC_PI_2
                } else {
                    0.0
                };
                est = est.compose(&Pose2::new(1.0, 0.0, turn - 2f64.to_radians()));
            }
            kfs.push(kf(i, est));
            lc.add_keyframe(&kfs, i.checked_sub(1)).unwrap();
        }
        let end_error = kfs[16].pose.distance(&Pose2::identity());
        assert!(end_error > 0.5, "{end_error}");
        let c = Closure {
            from: 0,
            to: 16,
            pose: Pose2::identity(),
            score: 1.0,
            match_information: None,
        };
        lc.add_closure(&kfs, &c).unwrap();
        lc.optimise(&mut kfs).unwrap();
        assert!(kfs[16].pose.distance(&Pose2::identity()) < 0.1);
        assert_eq!(kfs[0].pose, Pose2::identity());
    }
}
