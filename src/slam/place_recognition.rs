//! Finding places again: keyframes ranked by scan descriptor or Fourier signature (§11), and
//! the geometric verification of a candidate by scan matching against its neighbourhood.

use super::keyframes::Keyframe;
use super::local_map::keyframe_points;
use super::scan_descriptor::ScanDescriptor;
use super::scan_matcher::{MatchResult, ScanMatcherConfig, ScanReference, SearchWindow};
use crate::geometry::Pose2;
use crate::vision::signature::{Signature, dis, sim_abs};
use std::ops::Range;

/// A keyframe found by a descriptor or signature, with where to start verifying it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Index into the keyframe list it was ranked over.
    pub keyframe: usize,
    /// The query's base pose guessed from the candidate (map frame).
    pub guess: Pose2,
    /// Lower is more alike (descriptor distance in [0, 1], or signature Dis).
    pub distance: f64,
}

/// The scan descriptors of a keyframe list, kept parallel to it.
#[derive(Debug, Clone, Default)]
pub struct PlaceIndex {
    descriptors: Vec<ScanDescriptor>,
}

impl PlaceIndex {
    /// Descriptors for every keyframe of `keyframes`.
    pub fn build(keyframes: &[Keyframe]) -> Self {
        Self {
            descriptors: keyframes
                .iter()
                .map(|k| ScanDescriptor::from_scan(&k.scan, k.sensor_mount))
                .collect(),
        }
    }

    /// Adds the descriptor of one more keyframe.
    pub fn push(&mut self, keyframe: &Keyframe) {
        self.descriptors.push(ScanDescriptor::from_scan(
            &keyframe.scan,
            keyframe.sensor_mount,
        ));
    }

    pub fn len(&self) -> usize {
        self.descriptors.len()
    }

    pub fn is_empty(&self) -> bool {
        self.descriptors.is_empty()
    }

    /// The descriptor of keyframe `i`.
    pub fn descriptor(&self, i: usize) -> Option<&ScanDescriptor> {
        self.descriptors.get(i)
    }

    /// The `k` keyframes whose descriptors are nearest `query` among those `allowed`, each with
    /// the base pose that the descriptor's yaw suggests (the candidate's position, rotated).
    pub fn rank(
        &self,
        keyframes: &[Keyframe],
        query: &ScanDescriptor,
        allowed: impl Fn(usize) -> bool,
        k: usize,
    ) -> Vec<Candidate> {
        let out: Vec<Candidate> = self
            .descriptors
            .iter()
            .enumerate()
            .filter(|(i, d)| allowed(*i) && d.occupied_sectors() > 0)
            .filter_map(|(i, d)| {
                let m = d.distance(query).ok()?;
                let kf = keyframes.get(i)?;
                let guess = kf.pose.compose(&Pose2::new(0.0, 0.0, m.yaw_guess_rad));
                Some(Candidate {
                    keyframe: i,
                    guess,
                    distance: m.distance,
                })
            })
            .collect();
        spread_out(out, k)
    }
}

impl PlaceIndex {
    /// Like [`PlaceIndex::rank`], but compares full descriptors only for the `shortlist`
    /// allowed keyframes nearest by ring key (Scan Context's two-stage search), so the cost
    /// hardly grows with the map.
    pub fn rank_shortlisted(
        &self,
        keyframes: &[Keyframe],
        query: &ScanDescriptor,
        allowed: impl Fn(usize) -> bool,
        k: usize,
        shortlist: usize,
    ) -> Vec<Candidate> {
        let mut by_key: Vec<(f64, usize)> = self
            .descriptors
            .iter()
            .enumerate()
            .filter(|(i, d)| allowed(*i) && d.occupied_sectors() > 0)
            .map(|(i, d)| (d.key_distance(query), i))
            .collect();
        by_key.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        by_key.truncate(shortlist);
        let mut keep = vec![false; self.descriptors.len()];
        for (_, i) in by_key {
            keep[i] = true;
        }
        self.rank(keyframes, query, |i| keep[i], k)
    }
}

/// Whether the keyframe's image passes §11's absolute-similarity gate against `query`.
pub fn looks_alike(keyframe: &Keyframe, query: &Signature, min_sim_abs: f64) -> bool {
    keyframe
        .signature
        .as_ref()
        .is_some_and(|s| sim_abs(s, query) >= min_sim_abs)
}

/// The `k` keyframes whose signatures are nearest `query` by Dis among those `allowed` that
/// reach `min_sim_abs`; the candidate's own pose is the guess (signatures carry no yaw).
pub fn rank_signatures(
    keyframes: &[Keyframe],
    query: &Signature,
    allowed: impl Fn(usize) -> bool,
    min_sim_abs: f64,
    k: usize,
) -> Vec<Candidate> {
    if query.is_blank() {
        return Vec::new();
    }
    let out: Vec<Candidate> = keyframes
        .iter()
        .enumerate()
        .filter(|(i, _)| allowed(*i))
        .filter_map(|(i, kf)| {
            let s = kf.signature.as_ref()?;
            looks_alike(kf, query, min_sim_abs).then(|| Candidate {
                keyframe: i,
                guess: kf.pose,
                distance: dis(s, query),
            })
        })
        .collect();
    spread_out(out, k)
}

/// Keeps the best `k` candidates (lowest distance, then lowest index), skipping any within 1 m
/// of a better one (§11 step 1), so the list covers `k` distinct places.
fn spread_out(mut candidates: Vec<Candidate>, k: usize) -> Vec<Candidate> {
    candidates.sort_by(|a, b| {
        a.distance
            .total_cmp(&b.distance)
            .then(a.keyframe.cmp(&b.keyframe))
    });
    let mut kept: Vec<Candidate> = Vec::with_capacity(k);
    for c in candidates {
        if kept.len() == k {
            break;
        }
        if kept.iter().all(|o| o.guess.distance(&c.guess) > 1.0) {
            kept.push(c);
        }
    }
    kept
}

/// Matches `query` (points in the base frame) against the keyframes within `neighbours` indices
/// of `centre`, searching `window` around `guess`. `None` if there is nothing to match.
pub fn verify(
    keyframes: &[Keyframe],
    centre: usize,
    neighbours: usize,
    query: &[[f64; 2]],
    guess: &Pose2,
    window: &SearchWindow,
    cfg: &ScanMatcherConfig,
) -> Option<MatchResult> {
    let range = neighbourhood(centre, neighbours, keyframes.len());
    neighbourhood_reference(keyframes, range, cfg)?
        .match_points(query, guess, window)
        .ok()
}

/// Like [`verify`], for a narrow view: an alignment that leaves a direction free (a wall seen
/// head-on) is put where keyframe `centre` lies along it
/// ([`ScanReference::match_points_anchored`]).
pub fn verify_anchored(
    keyframes: &[Keyframe],
    centre: usize,
    neighbours: usize,
    query: &[[f64; 2]],
    guess: &Pose2,
    window: &SearchWindow,
    cfg: &ScanMatcherConfig,
) -> Option<MatchResult> {
    let anchor = keyframes.get(centre)?.pose;
    let range = neighbourhood(centre, neighbours, keyframes.len());
    neighbourhood_reference(keyframes, range, cfg)?
        .match_points_anchored(query, guess, window, &anchor)
        .ok()
}

/// The indices of the keyframes within `neighbours` of `centre`, clipped to `len`.
pub(crate) fn neighbourhood(centre: usize, neighbours: usize, len: usize) -> Range<usize> {
    centre.saturating_sub(neighbours)..(centre + neighbours + 1).min(len)
}

/// The scan-match reference of the keyframes in `range`, their points in the map frame.
pub(crate) fn neighbourhood_reference(
    keyframes: &[Keyframe],
    range: Range<usize>,
    cfg: &ScanMatcherConfig,
) -> Option<ScanReference> {
    let points = keyframe_points(keyframes, range, cfg.voxel_m);
    ScanReference::new(&points, cfg).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::Scan;
    use crate::slam::scan_matcher::scan_points;

    /// A 360-beam scan of the rectangle [-w/2, w/2] × [-h/2, h/2] with a post at (px, py), from `p`.
    fn room(p: &Pose2, w: f64, h: f64, post: (f64, f64)) -> Scan {
        let ranges: Vec<f32> = (0..360)
            .map(|i| {
                let b = p.theta + (f64::from(i) - 180.0).to_radians();
                let (s, c) = b.sin_cos();
                let mut t = f64::INFINITY;
                for (d, lim) in [(c, w / 2.0 - p.x), (c, -w / 2.0 - p.x)] {
                    if d.abs() > 1e-9 && lim / d > 0.0 {
                        t = t.min(lim / d);
                    }
                }
                for (d, lim) in [(s, h / 2.0 - p.y), (s, -h / 2.0 - p.y)] {
                    if d.abs() > 1e-9 && lim / d > 0.0 {
                        t = t.min(lim / d);
                    }
                }
                let (qx, qy) = (post.0 - p.x, post.1 - p.y);
                let along = qx * c + qy * s;
                let off = (qx * s - qy * c).abs();
                if along > 0.0 && off < 0.2 {
                    t = t.min(along - (0.04 - off * off).max(0.0).sqrt());
                }
                t as f32
            })
            .collect();
        Scan::new(
            -std::f64::consts::PI,
            std::f64::consts::PI - 1f64.to_radians(),
            1f64.to_radians(),
            0.05,
            20.0,
            &ranges,
        )
        .unwrap()
    }

    fn keyframe(id: usize, pose: Pose2, scan: Scan) -> Keyframe {
        Keyframe {
            id,
            stamp: id as f64,
            pose,
            scan,
            sensor_mount: Pose2::identity(),
            signature: None,
        }
    }

    #[test]
    fn the_right_room_ranks_first_and_verifies_while_a_wrong_one_does_not() {
        let rooms = [
            (6.0, 4.0, (1.0, 0.5)),
            (9.0, 3.0, (-2.0, 0.8)),
            (5.0, 5.0, (0.0, -1.5)),
        ];
        // Each room in its own place in the map, 100 m apart.
        let kfs: Vec<Keyframe> = rooms
            .iter()
            .enumerate()
            .map(|(i, &(w, h, post))| {
                let origin = Pose2::new(100.0 * i as f64, 0.0, 0.0);
                keyframe(i, origin, room(&Pose2::identity(), w, h, post))
            })
            .collect();
        let index = PlaceIndex::build(&kfs);
        // The robot stands in room 1, shifted and turned.
        let local = Pose2::new(0.4, -0.3, 0.7);
        let scan = room(&local, 9.0, 3.0, (-2.0, 0.8));
        let query = ScanDescriptor::from_scan(&scan, Pose2::identity());
        let ranked = index.rank(&kfs, &query, |_| true, 3);
        assert_eq!(ranked[0].keyframe, 1, "{ranked:?}");
        let cfg = ScanMatcherConfig::default();
        let pts = scan_points(&scan, &Pose2::identity());
        let window = SearchWindow::new(1.0, 0.5);
        let m = verify(&kfs, 1, 0, &pts, &ranked[0].guess, &window, &cfg).unwrap();
        let truth = kfs[1].pose.compose(&local);
        assert!(m.score > 0.9, "{m:?}");
        assert!(m.pose.distance(&truth) < 0.05, "{:?} vs {truth:?}", m.pose);
        // Room 2 is a different shape: the best pose there explains far fewer beams.
        let wrong = verify(&kfs, 2, 0, &pts, &kfs[2].pose, &window, &cfg).unwrap();
        assert!(wrong.score < 0.6, "{wrong:?}");
    }

    #[test]
    fn the_shortlist_compares_only_the_keyframes_nearest_by_ring_key() {
        use crate::slam::scan_descriptor::DescriptorConfig;
        let arc = |from_deg: f64, to_deg: f64, r: f64, n: usize| -> Vec<[f64; 2]> {
            (0..n)
                .map(|i| {
                    let a = (from_deg + (to_deg - from_deg) * i as f64 / n as f64).to_radians();
                    [r * a.cos(), r * a.sin()]
                })
                .collect()
        };
        let cfg = DescriptorConfig::default();
        let query = ScanDescriptor::from_points(&arc(0.0, 60.0, 5.5, 100), &cfg).unwrap();
        // Same ring key as the query but returns all round: far by the full comparison.
        let same_key = ScanDescriptor::from_points(&arc(0.0, 360.0, 5.5, 600), &cfg).unwrap();
        // The query's arc plus a few far returns: a different ring key, nearly the same columns.
        let mut pts = arc(0.0, 60.0, 5.5, 100);
        pts.extend(arc(0.0, 60.0, 15.5, 10));
        let same_shape = ScanDescriptor::from_points(&pts, &cfg).unwrap();
        assert!(query.key_distance(&same_key) < query.key_distance(&same_shape));
        let kfs: Vec<Keyframe> = (0..2)
            .map(|i| {
                keyframe(
                    i,
                    Pose2::new(10.0 * i as f64, 0.0, 0.0),
                    room(&Pose2::identity(), 4.0, 4.0, (1.0, 1.0)),
                )
            })
            .collect();
        let index = PlaceIndex {
            descriptors: vec![same_key, same_shape],
        };
        assert_eq!(index.rank(&kfs, &query, |_| true, 1)[0].keyframe, 1);
        assert_eq!(
            index.rank_shortlisted(&kfs, &query, |_| true, 1, 2)[0].keyframe,
            1
        );
        assert_eq!(
            index.rank_shortlisted(&kfs, &query, |_| true, 1, 1)[0].keyframe,
            0
        );
    }

    #[test]
    fn candidates_closer_than_a_metre_to_a_better_one_are_skipped() {
        let c = |i: usize, x: f64, d: f64| Candidate {
            keyframe: i,
            guess: Pose2::new(x, 0.0, 0.0),
            distance: d,
        };
        let kept = spread_out(vec![c(0, 0.0, 0.1), c(1, 0.5, 0.2), c(2, 3.0, 0.3)], 2);
        assert_eq!(kept.iter().map(|k| k.keyframe).collect::<Vec<_>>(), [0, 2]);
    }
}
