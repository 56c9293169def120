//! A lidar place descriptor, so that kidnap recovery and loop closure work without a camera.
//!
//! Scan-Context-like polar signature: the scan's returns (in the base frame) fall into
//! `rings × sectors` cells around the base; each sector's column is the range histogram of its
//! returns. Two descriptors are compared by the best circular column shift (cosine distance of
//! the columns, weighted by overlap), which also gives the heading difference as the scan
//! matcher's initial guess. A rotation-invariant ring key (the histogram of all returns over the
//! rings) ranks a database cheaply before the full comparison.

use crate::geometry::{Pose2, wrap_angle};
use crate::sensors::Scan;
use std::f64::consts::PI;
use thiserror::Error;

/// Version byte of the binary encoding.
pub const DESCRIPTOR_VERSION: u8 = 1;

/// Shape of a descriptor.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DescriptorConfig {
    /// Concentric rings of equal width out to `max_range_m` (default 20).
    pub rings: u16,
    /// Angular sectors over 360° (default 60, i.e. 6°).
    pub sectors: u16,
    /// Returns beyond this range are ignored (default 20 m).
    pub max_range_m: f32,
}

impl Default for DescriptorConfig {
    fn default() -> Self {
        Self {
            rings: 20,
            sectors: 60,
            max_range_m: 20.0,
        }
    }
}

/// Why a descriptor could not be built or decoded.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DescriptorError {
    #[error("invalid descriptor shape: {0}")]
    InvalidConfig(&'static str),
    #[error("unsupported descriptor version {0}")]
    Version(u8),
    #[error("descriptor bytes truncated or malformed: {0}")]
    Malformed(&'static str),
    #[error("descriptors of different shapes cannot be compared")]
    ShapeMismatch,
}

/// A polar place descriptor of one scan.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanDescriptor {
    rings: u16,
    sectors: u16,
    max_range_m: f32,
    /// Row-major `sectors × rings`: per sector, the fraction of its returns in each ring.
    cells: Vec<f32>,
    /// Rotation-invariant key: fraction of all returns in each ring.
    ring_key: Vec<f32>,
    /// `cells` with each column scaled to unit length (empty columns stay zero), so a column
    /// cosine is one dot product.
    unit: Vec<f32>,
    /// Whether each sector's column holds a return.
    filled: Vec<bool>,
}

/// The outcome of comparing two descriptors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescriptorMatch {
    /// In [0, 1]: 0 = identical after the best rotation, 1 = nothing in common.
    pub distance: f64,
    /// Heading of the second scan's base relative to the first's, in radians.
    pub yaw_guess_rad: f64,
}

/// Dot product of two equal-length slices, in four lanes so that it vectorises.
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            lanes[l] += x[l] * y[l];
        }
    }
    lanes.iter().sum::<f32>() + tail
}

impl ScanDescriptor {
    /// The descriptor of `scan`, seen from a sensor at `mount` on the base, with the default shape.
    pub fn from_scan(scan: &Scan, mount: Pose2) -> Self {
        Self::from_points(&Self::points(scan, &mount), &DescriptorConfig::default())
            .unwrap_or_else(|_| Self::empty(&DescriptorConfig::default()))
    }

    /// The descriptor of `scan` with a chosen shape.
    pub fn from_scan_with(
        scan: &Scan,
        mount: Pose2,
        cfg: &DescriptorConfig,
    ) -> Result<Self, DescriptorError> {
        Self::from_points(&Self::points(scan, &mount), cfg)
    }

    fn points(scan: &Scan, mount: &Pose2) -> Vec<[f64; 2]> {
        scan.returns()
            .map(|(b, r)| {
                let r = f64::from(r);
                let (x, y) = mount.transform_point(r * b.cos(), r * b.sin());
                [x, y]
            })
            .collect()
    }

    fn empty(cfg: &DescriptorConfig) -> Self {
        Self {
            rings: cfg.rings,
            sectors: cfg.sectors,
            max_range_m: cfg.max_range_m,
            cells: vec![0.0; usize::from(cfg.rings) * usize::from(cfg.sectors)],
            ring_key: vec![0.0; usize::from(cfg.rings)],
            unit: vec![0.0; usize::from(cfg.rings) * usize::from(cfg.sectors)],
            filled: vec![false; usize::from(cfg.sectors)],
        }
    }

    /// Recomputes the unit columns and the filled flags from `cells`.
    fn with_unit_columns(mut self) -> Self {
        let nr = usize::from(self.rings);
        self.unit.clear();
        self.filled.clear();
        for col in self.cells.chunks(nr) {
            let norm = col
                .iter()
                .map(|&v| f64::from(v).powi(2))
                .sum::<f64>()
                .sqrt();
            self.filled.push(norm > 0.0);
            let scale = if norm > 0.0 { 1.0 / norm } else { 0.0 };
            self.unit
                .extend(col.iter().map(|&v| (f64::from(v) * scale) as f32));
        }
        self
    }

    /// The descriptor of points in the base frame.
    pub fn from_points(
        points: &[[f64; 2]],
        cfg: &DescriptorConfig,
    ) -> Result<Self, DescriptorError> {
        if cfg.rings == 0 || cfg.sectors < 2 {
            return Err(DescriptorError::InvalidConfig(
                "need ≥ 1 ring and ≥ 2 sectors",
            ));
        }
        if !(cfg.max_range_m.is_finite() && cfg.max_range_m > 0.0) {
            return Err(DescriptorError::InvalidConfig(
                "max_range_m must be positive",
            ));
        }
        let mut d = Self::empty(cfg);
        let (nr, ns) = (usize::from(cfg.rings), usize::from(cfg.sectors));
        let max_r = f64::from(cfg.max_range_m);
        let mut per_sector = vec![0u32; ns];
        let mut total = 0u32;
        for p in points {
            let r = p[0].hypot(p[1]);
            if !(r.is_finite() && r < max_r) {
                continue;
            }
            let ring = ((r / max_r) * nr as f64) as usize;
            let a = p[1].atan2(p[0]).rem_euclid(2.0 * PI);
            let sector = ((a / (2.0 * PI)) * ns as f64) as usize % ns;
            d.cells[sector * nr + ring.min(nr - 1)] += 1.0;
            d.ring_key[ring.min(nr - 1)] += 1.0;
            per_sector[sector] += 1;
            total += 1;
        }
        for (s, &n) in per_sector.iter().enumerate() {
            if n > 0 {
                for v in &mut d.cells[s * nr..(s + 1) * nr] {
                    *v /= n as f32;
                }
            }
        }
        if total > 0 {
            for v in &mut d.ring_key {
                *v /= total as f32;
            }
        }
        Ok(d.with_unit_columns())
    }

    /// Number of sectors that hold at least one return.
    pub fn occupied_sectors(&self) -> usize {
        let nr = usize::from(self.rings);
        self.cells
            .chunks(nr)
            .filter(|c| c.iter().any(|&v| v > 0.0))
            .count()
    }

    /// L1 distance of the rotation-invariant ring keys, in [0, 2]; for ranking a database.
    pub fn key_distance(&self, other: &Self) -> f64 {
        self.ring_key
            .iter()
            .zip(&other.ring_key)
            .map(|(a, b)| f64::from((a - b).abs()))
            .sum()
    }

    fn unit_column(&self, s: usize) -> &[f32] {
        let nr = usize::from(self.rings);
        &self.unit[s * nr..(s + 1) * nr]
    }

    /// Distance at a shift of `k` sectors: column j of `self` against column j − k of `other`
    /// (mean cosine over the sectors where either holds returns).
    /// `filled_sum` is the number of filled sectors of both descriptors together.
    fn shifted_distance(&self, other: &Self, k: usize, filled_sum: usize) -> f64 {
        let ns = usize::from(self.sectors);
        let (mut sum_cos, mut both) = (0.0f64, 0usize);
        for j in (0..ns).filter(|&j| self.filled[j]) {
            let jb = (j + ns - k) % ns;
            if other.filled[jb] {
                both += 1;
                sum_cos += f64::from(dot(self.unit_column(j), other.unit_column(jb)));
            }
        }
        let either = filled_sum - both;
        if either == 0 {
            1.0
        } else {
            1.0 - sum_cos / either as f64
        }
    }

    /// Distance after the best circular shift, and the heading of `other` relative to `self`
    /// (sub-sector by a parabola through the best shift and its neighbours).
    pub fn distance(&self, other: &Self) -> Result<DescriptorMatch, DescriptorError> {
        if self.rings != other.rings
            || self.sectors != other.sectors
            || self.max_range_m != other.max_range_m
        {
            return Err(DescriptorError::ShapeMismatch);
        }
        let ns = usize::from(self.sectors);
        let count = |d: &Self| d.filled.iter().filter(|&&f| f).count();
        let filled_sum = count(self) + count(other);
        let curve: Vec<f64> = (0..ns)
            .map(|k| self.shifted_distance(other, k, filled_sum))
            .collect();
        let (best, &dist) = curve
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
            .unwrap_or((0, &1.0));
        let (l, r) = (curve[(best + ns - 1) % ns], curve[(best + 1) % ns]);
        let den = l - 2.0 * dist + r;
        let frac = if den > 1e-12 {
            (0.5 * (l - r) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let step = 2.0 * PI / ns as f64;
        Ok(DescriptorMatch {
            distance: dist.clamp(0.0, 1.0),
            yaw_guess_rad: wrap_angle((best as f64 + frac) * step),
        })
    }

    /// Ranks `database` against `self`: the `key_candidates` nearest by ring key get the full
    /// comparison; returns (index, match) sorted by distance, best first.
    pub fn rank(
        &self,
        database: &[ScanDescriptor],
        key_candidates: usize,
    ) -> Vec<(usize, DescriptorMatch)> {
        let mut by_key: Vec<(usize, f64)> = database
            .iter()
            .enumerate()
            .map(|(i, d)| (i, self.key_distance(d)))
            .collect();
        by_key.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let mut out: Vec<(usize, DescriptorMatch)> = by_key
            .iter()
            .take(key_candidates.max(1))
            .filter_map(|&(i, _)| self.distance(&database[i]).ok().map(|m| (i, m)))
            .collect();
        out.sort_by(|a, b| a.1.distance.total_cmp(&b.1.distance).then(a.0.cmp(&b.0)));
        out
    }

    /// Compact little-endian encoding: version (u8), rings (u16), sectors (u16), max range
    /// (f32), then the cells quantised to u8 (value·255), sector-major.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(9 + self.cells.len());
        out.push(DESCRIPTOR_VERSION);
        out.extend_from_slice(&self.rings.to_le_bytes());
        out.extend_from_slice(&self.sectors.to_le_bytes());
        out.extend_from_slice(&self.max_range_m.to_le_bytes());
        out.extend(
            self.cells
                .iter()
                .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8),
        );
        // The ring key needs the return counts, which the columns lose: store it too.
        out.extend(
            self.ring_key
                .iter()
                .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8),
        );
        out
    }

    /// Decodes `to_bytes` output, refusing other versions and malformed lengths.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, DescriptorError> {
        let (&version, rest) = bytes
            .split_first()
            .ok_or(DescriptorError::Malformed("empty"))?;
        if version != DESCRIPTOR_VERSION {
            return Err(DescriptorError::Version(version));
        }
        if rest.len() < 8 {
            return Err(DescriptorError::Malformed("header"));
        }
        let rings = u16::from_le_bytes([rest[0], rest[1]]);
        let sectors = u16::from_le_bytes([rest[2], rest[3]]);
        let max_range_m = f32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]);
        let cfg = DescriptorConfig {
            rings,
            sectors,
            max_range_m,
        };
        let mut d =
            Self::from_points(&[], &cfg).map_err(|_| DescriptorError::Malformed("shape"))?;
        let n = d.cells.len();
        let body = &rest[8..];
        if body.len() != n + usize::from(rings) {
            return Err(DescriptorError::Malformed("length"));
        }
        for (c, &b) in d.cells.iter_mut().zip(&body[..n]) {
            *c = f32::from(b) / 255.0;
        }
        for (c, &b) in d.ring_key.iter_mut().zip(&body[n..]) {
            *c = f32::from(b) / 255.0;
        }
        Ok(d.with_unit_columns())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::synthetic_room::{carmen_scans, random_room, scan_room};

    #[test]
    fn the_same_room_seen_rotated_and_shifted_ranks_first() {
        let home = Pose2::new(3.0, 2.5, 0.0);
        let rooms: Vec<_> = (0..12u64)
            .map(|s| {
                let w = 6.0 + (s % 4) as f64;
                let h = 5.0 + (s % 3) as f64;
                random_room(100 + s, w, h, 8, &[home, Pose2::new(3.3, 2.3, 0.0)])
            })
            .collect();
        let db: Vec<ScanDescriptor> = rooms
            .iter()
            .enumerate()
            .map(|(i, r)| {
                ScanDescriptor::from_scan(
                    &scan_room(r, &home, 541, 1.5 * PI, 20.0, 0.01, i as u64),
                    Pose2::identity(),
                )
            })
            .collect();
        for (i, room) in rooms.iter().enumerate() {
            let yaw = 0.7 * ((i % 3) as f64 - 1.0) + 0.2; // −0.5, 0.2, 0.9 rad
            let query_pose = Pose2::new(3.3, 2.3, yaw);
            let q = ScanDescriptor::from_scan(
                &scan_room(room, &query_pose, 541, 1.5 * PI, 20.0, 0.01, 50 + i as u64),
                Pose2::identity(),
            );
            let ranked = q.rank(&db, db.len());
            assert_eq!(ranked[0].0, i, "room {i}: {ranked:?}");
            // The query's heading relative to the database scan (seen from the database scan).
            let m = db[i].distance(&q).unwrap();
            eprintln!("room {i}: yaw guess {:.3} truth {yaw:.3}", m.yaw_guess_rad);
            assert!(
                wrap_angle(m.yaw_guess_rad - yaw).abs() < 15f64.to_radians(),
                "room {i}: {} vs {yaw}",
                m.yaw_guess_rad
            );
        }
    }

    /// The column-shift distance computed directly from the cells, as first written.
    fn reference_shifted_distance(a: &ScanDescriptor, b: &ScanDescriptor, k: usize) -> f64 {
        let (ns, nr) = (usize::from(a.sectors), usize::from(a.rings));
        let (mut sum_cos, mut either) = (0.0, 0usize);
        for j in 0..ns {
            let x = &a.cells[j * nr..(j + 1) * nr];
            let jb = (j + ns - k) % ns;
            let y = &b.cells[jb * nr..(jb + 1) * nr];
            let dot: f64 = x.iter().zip(y).map(|(p, q)| f64::from(p * q)).sum();
            let na: f64 = x.iter().map(|p| f64::from(p * p)).sum();
            let nb: f64 = y.iter().map(|q| f64::from(q * q)).sum();
            if na > 0.0 || nb > 0.0 {
                either += 1;
                if na > 0.0 && nb > 0.0 {
                    sum_cos += dot / (na.sqrt() * nb.sqrt());
                }
            }
        }
        if either == 0 {
            1.0
        } else {
            1.0 - sum_cos / either as f64
        }
    }

    #[test]
    fn unit_column_distance_equals_the_direct_cosine_formula() {
        let home = Pose2::new(3.0, 2.5, 0.0);
        let room = random_room(7, 7.0, 5.0, 8, &[home]);
        // A 270° scan leaves sectors empty, so the filled-sector bookkeeping is exercised.
        let a = ScanDescriptor::from_scan(
            &scan_room(&room, &home, 541, 1.5 * PI, 20.0, 0.01, 1),
            Pose2::identity(),
        );
        let b = ScanDescriptor::from_scan(
            &scan_room(
                &room,
                &Pose2::new(3.4, 2.2, 1.0),
                541,
                1.5 * PI,
                20.0,
                0.01,
                2,
            ),
            Pose2::identity(),
        );
        let filled = a.filled.iter().chain(&b.filled).filter(|&&f| f).count();
        for k in 0..usize::from(a.sectors) {
            let fast = a.shifted_distance(&b, k, filled);
            let direct = reference_shifted_distance(&a, &b, k);
            assert!(
                (fast - direct).abs() < 1e-5,
                "shift {k}: {fast} vs {direct}"
            );
        }
    }

    #[test]
    fn a_pure_rotation_of_a_full_circle_scan_is_recovered_exactly() {
        let room = random_room(5, 8.0, 7.0, 10, &[Pose2::new(4.0, 3.0, 0.0)]);
        let a = Pose2::new(4.0, 3.0, 0.0);
        let b = Pose2::new(4.0, 3.0, 1.2);
        let sa = scan_room(&room, &a, 720, 2.0 * PI - PI / 360.0, 20.0, 0.0, 1);
        let sb = scan_room(&room, &b, 720, 2.0 * PI - PI / 360.0, 20.0, 0.0, 2);
        let (da, db) = (
            ScanDescriptor::from_scan(&sa, Pose2::identity()),
            ScanDescriptor::from_scan(&sb, Pose2::identity()),
        );
        let m = da.distance(&db).unwrap();
        assert!(m.distance < 0.15, "{}", m.distance);
        assert!(
            (m.yaw_guess_rad - 1.2).abs() < 3f64.to_radians(),
            "{}",
            m.yaw_guess_rad
        );
        assert!(da.key_distance(&db) < 0.1);
    }

    #[test]
    fn encoding_round_trips_and_refuses_bad_bytes() {
        let room = random_room(9, 8.0, 6.0, 6, &[Pose2::new(3.0, 3.0, 0.0)]);
        let s = scan_room(&room, &Pose2::new(3.0, 3.0, 0.0), 181, PI, 20.0, 0.01, 1);
        let d = ScanDescriptor::from_scan(&s, Pose2::identity());
        let bytes = d.to_bytes();
        assert_eq!(bytes[0], DESCRIPTOR_VERSION);
        assert_eq!(bytes.len(), 9 + 20 * 60 + 20);
        let back = ScanDescriptor::from_bytes(&bytes).unwrap();
        assert!(d.distance(&back).unwrap().distance < 0.01);
        assert_eq!(back.to_bytes(), bytes);
        let mut wrong = bytes.clone();
        wrong[0] = 9;
        assert_eq!(
            ScanDescriptor::from_bytes(&wrong),
            Err(DescriptorError::Version(9))
        );
        assert!(ScanDescriptor::from_bytes(&bytes[..bytes.len() - 1]).is_err());
        assert!(ScanDescriptor::from_bytes(&[]).is_err());
        let mut zero = bytes.clone();
        zero[1] = 0;
        zero[2] = 0;
        assert!(ScanDescriptor::from_bytes(&zero).is_err());
        let other = ScanDescriptor::from_scan_with(
            &s,
            Pose2::identity(),
            &DescriptorConfig {
                sectors: 30,
                ..DescriptorConfig::default()
            },
        )
        .unwrap();
        assert_eq!(d.distance(&other), Err(DescriptorError::ShapeMismatch));
    }

    #[test]
    fn the_mount_moves_points_into_the_base_frame() {
        let room = random_room(3, 8.0, 6.0, 6, &[Pose2::new(3.0, 3.0, 0.0)]);
        let base = Pose2::new(3.0, 3.0, 0.4);
        let mount = Pose2::new(0.3, 0.0, 0.5);
        let s_base = scan_room(&room, &base, 541, 1.5 * PI, 20.0, 0.0, 1);
        let s_mounted = scan_room(&room, &base.compose(&mount), 541, 1.5 * PI, 20.0, 0.0, 1);
        let a = ScanDescriptor::from_scan(&s_base, Pose2::identity());
        let b = ScanDescriptor::from_scan(&s_mounted, mount);
        let m = a.distance(&b).unwrap();
        assert!(
            m.yaw_guess_rad.abs() < 6f64.to_radians(),
            "{}",
            m.yaw_guess_rad
        );
        assert!(m.distance < 0.35, "{}", m.distance);
    }

    /// Per log: the fraction of revisit queries whose best match (excluding the query and its
    /// two neighbours in time on each side) lies within 2 m by the reference poses. Measured
    /// recall is low on csail (long uniform corridors); verification by the scan matcher and
    /// the top-k candidates, not the top-1, are what the pipeline should rely on.
    fn carmen_recall(log: &str, query_step: usize) -> (f64, usize) {
        let scans = carmen_scans(log);
        let db: Vec<ScanDescriptor> = scans
            .iter()
            .map(|(_, s)| ScanDescriptor::from_scan(s, Pose2::identity()))
            .collect();
        let (mut hit, mut total) = (0, 0);
        for q in (0..scans.len()).step_by(query_step) {
            // Only queries whose place was visited at another time count.
            // Only queries whose place was seen at another time facing within 45° count (the
            // 180° scanners share no view with a revisit in the opposite direction).
            let revisited = (0..scans.len()).any(|k| {
                k.abs_diff(q) > 2
                    && scans[k].0.distance(&scans[q].0) < 1.0
                    && wrap_angle(scans[k].0.theta - scans[q].0.theta).abs() < PI / 4.0
            });
            if !revisited {
                continue;
            }
            let others: Vec<usize> = (0..scans.len()).filter(|k| k.abs_diff(q) > 2).collect();
            let cand: Vec<ScanDescriptor> = others.iter().map(|&k| db[k].clone()).collect();
            let ranked = db[q].rank(&cand, 50);
            let best = others[ranked[0].0];
            total += 1;
            if scans[best].0.distance(&scans[q].0) < 2.0 {
                hit += 1;
            }
        }
        (hit as f64 / total.max(1) as f64, total)
    }

    #[test]
    fn real_carmen_revisits_rank_near_places_first() {
        for (log, step, min_recall) in [
            ("intel-corrected.log.gz", 15, 0.5),
            ("csail-corrected.log.gz", 2, 0.3),
        ] {
            let (recall, total) = carmen_recall(log, step);
            eprintln!("{log}: revisit recall@1 {recall:.2} over {total} queries");
            assert!(total >= 10, "{log}: {total} queries");
            assert!(
                recall >= min_recall,
                "{log}: recall {recall:.2} over {total} queries"
            );
        }
    }

    #[test]
    fn real_carmen_neighbours_in_time_beat_far_places() {
        // Consecutive scans (about 1 m and up to 20° apart) are nearer in descriptor space than
        // scans more than 10 m away.
        let scans = carmen_scans("intel-corrected.log.gz");
        let d: Vec<ScanDescriptor> = scans
            .iter()
            .map(|(_, s)| ScanDescriptor::from_scan(s, Pose2::identity()))
            .collect();
        let (mut wins, mut total) = (0, 0);
        for q in (1..scans.len()).step_by(20) {
            let near = d[q].distance(&d[q - 1]).unwrap().distance;
            for k in (0..scans.len()).step_by(37) {
                if scans[k].0.distance(&scans[q].0) > 10.0 {
                    total += 1;
                    if near < d[q].distance(&d[k]).unwrap().distance {
                        wins += 1;
                    }
                }
            }
        }
        let rate = wins as f64 / total as f64;
        eprintln!("intel: consecutive scan nearer than a far place in {wins}/{total}");
        assert!(rate > 0.8, "{wins}/{total}");
    }
}
