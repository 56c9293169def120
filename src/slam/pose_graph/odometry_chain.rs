//! The pose graph's odometry chain (its edges k → k+1) with prefix sums of the propagated
//! covariance, so that the chain between any two nodes and its covariance cost O(1) each (a
//! loop check per loop edge used to walk the whole chain between its nodes).

use super::{EdgeKind, PoseGraph, rotation};
use crate::geometry::Pose2;
use nalgebra::{Matrix3, Vector3};

/// Σ over chain edges of the terms of M(h − q) A Mᵀ(h − q), where A is an edge's covariance
/// turned into the chain frame, q the position it leads to, h the chain's end and
/// M(d) = I + u(d) e₃ᵀ with u(d) = (−d_y, d_x, 0) (how a turn at q moves the end).
#[derive(Debug, Clone, Copy)]
struct CovarianceSums {
    /// Σ A.
    a: Matrix3<f64>,
    /// Σ A's third row.
    r: Vector3<f64>,
    /// Σ u(q) (third row of A)ᵀ.
    ur: Matrix3<f64>,
    /// Σ A₃₃ (the heading variance).
    w: f64,
    /// Σ A₃₃ u(q).
    wu: Vector3<f64>,
    /// Σ A₃₃ u(q) u(q)ᵀ.
    wuu: Matrix3<f64>,
}

impl CovarianceSums {
    fn zero() -> Self {
        Self {
            a: Matrix3::zeros(),
            r: Vector3::zeros(),
            ur: Matrix3::zeros(),
            w: 0.0,
            wu: Vector3::zeros(),
            wuu: Matrix3::zeros(),
        }
    }

    fn plus(&self, a: &Matrix3<f64>, q: &Pose2) -> Self {
        let u = lever(q);
        let r = a.row(2).transpose();
        let w = a[(2, 2)];
        Self {
            a: self.a + a,
            r: self.r + r,
            ur: self.ur + u * r.transpose(),
            w: self.w + w,
            wu: self.wu + u * w,
            wuu: self.wuu + u * u.transpose() * w,
        }
    }

    fn minus(&self, o: &Self) -> Self {
        Self {
            a: self.a - o.a,
            r: self.r - o.r,
            ur: self.ur - o.ur,
            w: self.w - o.w,
            wu: self.wu - o.wu,
            wuu: self.wuu - o.wuu,
        }
    }

    /// Σ M(h − q) A M(h − q)ᵀ for the chain's end h.
    fn covariance_at(&self, h: &Pose2) -> Matrix3<f64> {
        let uh = lever(h);
        let cross = uh * self.r.transpose() - self.ur;
        let turn =
            uh * uh.transpose() * self.w - uh * self.wu.transpose() - self.wu * uh.transpose()
                + self.wuu;
        self.a + cross + cross.transpose() + turn
    }
}

/// u(p) = (−p_y, p_x, 0): a unit turn about the origin moves point p by u(p).
fn lever(p: &Pose2) -> Vector3<f64> {
    Vector3::new(-p.y, p.x, 0.0)
}

/// The odometry chain of a graph, composed from node 0.
#[derive(Debug, Clone)]
pub(super) struct OdometryChain {
    /// Node k's pose composed along the chain.
    poses: Vec<Pose2>,
    /// Breaks (a missing or singular odometry edge) before node k.
    breaks: Vec<usize>,
    /// Covariance sums over the chain edges before node k.
    sums: Vec<CovarianceSums>,
}

impl OdometryChain {
    pub(super) fn new(graph: &PoseGraph) -> Self {
        let n = graph.nodes.len();
        let mut odo = vec![None; n];
        for e in &graph.edges {
            if e.kind == EdgeKind::Odometry && e.to == e.from + 1 && odo[e.from].is_none() {
                odo[e.from] = Some(e);
            }
        }
        let mut poses = Vec::with_capacity(n);
        let mut breaks = Vec::with_capacity(n);
        let mut sums = Vec::with_capacity(n);
        let (mut pose, mut broken, mut sum) = (Pose2::identity(), 0, CovarianceSums::zero());
        for edge in odo {
            poses.push(pose);
            breaks.push(broken);
            sums.push(sum);
            match edge.and_then(|e| Some((e.measurement, e.information.try_inverse()?))) {
                Some((z, cov)) => {
                    let rot = rotation(pose.theta);
                    pose = pose.compose(&z);
                    sum = sum.plus(&(rot * cov * rot.transpose()), &pose);
                }
                None => broken += 1,
            }
        }
        Self {
            poses,
            breaks,
            sums,
        }
    }

    /// Node `hi` seen from node `lo` along the chain, with the propagated covariance in `lo`'s
    /// frame; `None` where the chain is broken between them.
    pub(super) fn between(&self, lo: usize, hi: usize) -> Option<(Pose2, Matrix3<f64>)> {
        if lo > hi || self.breaks.get(hi)? != self.breaks.get(lo)? {
            return None;
        }
        let (from, to) = (self.poses[lo], self.poses[hi]);
        let cov = self.sums[hi].minus(&self.sums[lo]).covariance_at(&to);
        let rot = rotation(from.theta);
        Some((from.between(&to), rot.transpose() * cov * rot))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::pose_graph::Edge;

    /// The chain walked edge by edge, propagating the covariance through both Jacobians of
    /// the composition (what the sums must reproduce).
    fn walked(graph: &PoseGraph, lo: usize, hi: usize) -> Option<(Pose2, Matrix3<f64>)> {
        let (mut t, mut cov) = (Pose2::identity(), Matrix3::zeros());
        for k in lo..hi {
            let z = graph
                .edges
                .iter()
                .find(|e| e.kind == EdgeKind::Odometry && e.from == k && e.to == k + 1)?;
            let zc = z.information.try_inverse()?;
            let (s, c) = t.theta.sin_cos();
            let (dx, dy) = (z.measurement.x, z.measurement.y);
            let j1 = Matrix3::new(
                1.0,
                0.0,
                -s * dx - c * dy,
                0.0,
                1.0,
                c * dx - s * dy,
                0.0,
                0.0,
                1.0,
            );
            let j2 = rotation(t.theta);
            cov = j1 * cov * j1.transpose() + j2 * zc * j2.transpose();
            t = t.compose(&z.measurement);
        }
        Some((t, cov))
    }

    #[test]
    fn prefix_sums_give_the_covariance_walking_the_chain_gives() {
        let mut g = PoseGraph::new();
        let mut pose = Pose2::new(40.0, -25.0, 2.0);
        g.add_node(pose).unwrap();
        for k in 0..60usize {
            let kf = k as f64;
            let z = Pose2::new(
                0.3 + 0.01 * kf,
                0.05 * (kf * 0.7).sin(),
                0.2 * (kf * 0.3).cos(),
            );
            pose = pose.compose(&z);
            g.add_node(pose).unwrap();
            // Node 30 has no odometry to 31: the chain breaks there.
            if k != 30 {
                let sxy = 0.02 + 0.001 * kf;
                let sth = 0.01 + 0.0005 * kf;
                let info = Matrix3::new(
                    1.0 / (sxy * sxy),
                    30.0,
                    0.0,
                    30.0,
                    1.0 / (sxy * sxy),
                    0.0,
                    0.0,
                    0.0,
                    1.0 / (sth * sth),
                );
                g.add_edge(Edge {
                    from: k,
                    to: k + 1,
                    measurement: z,
                    information: info,
                    kind: EdgeKind::Odometry,
                })
                .unwrap();
            }
        }
        let chain = OdometryChain::new(&g);
        for (lo, hi) in [
            (0, 0),
            (0, 30),
            (3, 17),
            (12, 29),
            (31, 60),
            (40, 41),
            (5, 45),
            (29, 33),
        ] {
            let expected = walked(&g, lo, hi);
            let got = chain.between(lo, hi);
            assert_eq!(expected.is_some(), got.is_some(), "{lo}..{hi}");
            if let (Some((te, ce)), Some((tg, cg))) = (expected, got) {
                assert!(te.distance(&tg) < 1e-9, "{lo}..{hi}: {te:?} vs {tg:?}");
                assert!((te.theta - tg.theta).abs() < 1e-9);
                let scale = ce.abs().max().max(1e-12);
                assert!(
                    (ce - cg).abs().max() < 1e-9 * scale,
                    "{lo}..{hi}:\n{ce}\n{cg}"
                );
            }
        }
        assert!(chain.between(10, 5).is_none());
        assert!(chain.between(0, 61).is_none());
    }
}
