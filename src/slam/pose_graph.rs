//! An SE(2) pose graph over keyframes: nodes are base poses, edges relative poses with a 3×3
//! information matrix (odometry and loop closures). Optimised with Levenberg-Marquardt on the
//! sparse normal equations (block Cholesky, minimum-degree order), the first node fixed. Loop
//! edges pass through a robust kernel (dynamic covariance scaling by default), so one wrong
//! loop closure is down-weighted instead of bending the whole graph.

mod block_cholesky;
mod odometry_chain;

use crate::geometry::{Pose2, wrap_angle};
use block_cholesky::{BlockMatrix, Symbolic};
use nalgebra::{Matrix3, Vector3};
use odometry_chain::OdometryChain;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The 99.9 % quantile of χ² with 3 degrees of freedom: the first pass's DCS Φ on a loop's
/// (rescaled) consistency with odometry.
const LOOP_GATE_CHI2: f64 = 16.27;

/// What an edge stands for; the robust kernel applies to loop edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EdgeKind {
    Odometry,
    Loop,
}

/// A constraint: node `to` seen from node `from` is `measurement`, with `information` (the
/// inverse covariance of (x, y, θ) in `from`'s frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    pub measurement: Pose2,
    pub information: Matrix3<f64>,
    pub kind: EdgeKind,
}

/// A robust kernel on an edge's squared Mahalanobis error s = eᵀΩe.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RobustKernel {
    /// Plain least squares.
    None,
    /// Huber: quadratic up to √s = delta, linear beyond.
    Huber { delta: f64 },
    /// Dynamic covariance scaling (Agarwal et al. 2013): the edge's information is scaled by
    /// min(1, 2Φ/(Φ + s))², a bounded cost 3Φ − 4Φ²/(Φ + s) beyond s = Φ.
    Dcs { phi: f64 },
}

impl RobustKernel {
    /// (cost ρ(s), weight ρ'(s)).
    fn apply(&self, s: f64) -> (f64, f64) {
        match *self {
            RobustKernel::None => (s, 1.0),
            RobustKernel::Huber { delta } => {
                let r = s.sqrt();
                if r <= delta {
                    (s, 1.0)
                } else {
                    (2.0 * delta * r - delta * delta, delta / r)
                }
            }
            RobustKernel::Dcs { phi } => {
                if s <= phi {
                    (s, 1.0)
                } else {
                    let k = 2.0 * phi / (phi + s);
                    (3.0 * phi - 4.0 * phi * phi / (phi + s), k * k)
                }
            }
        }
    }

    fn is_valid(&self) -> bool {
        match *self {
            RobustKernel::None => true,
            RobustKernel::Huber { delta } => delta.is_finite() && delta > 0.0,
            RobustKernel::Dcs { phi } => phi.is_finite() && phi > 0.0,
        }
    }
}

/// Optimiser settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimizerConfig {
    /// Levenberg-Marquardt iterations at most (default 50).
    pub max_iterations: usize,
    /// Stop when the relative cost decrease falls below this (default 1e-9).
    pub relative_tolerance: f64,
    /// Kernel on loop edges (default DCS with Φ = 1).
    pub loop_kernel: RobustKernel,
    /// Kernel on odometry edges (default none).
    pub odometry_kernel: RobustKernel,
}

impl Default for OptimizerConfig {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            relative_tolerance: 1e-9,
            loop_kernel: RobustKernel::Dcs { phi: 1.0 },
            odometry_kernel: RobustKernel::None,
        }
    }
}

/// What an optimisation did.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeReport {
    pub iterations: usize,
    /// Robust cost before and after.
    pub initial_cost: f64,
    pub final_cost: f64,
    /// Whether the relative tolerance was reached before the iteration limit.
    pub converged: bool,
    /// The kernel weight of each edge at the solution (1 = fully trusted, near 0 = rejected).
    pub edge_weights: Vec<f64>,
    /// Off-diagonal blocks of the Cholesky factor (fill-in).
    pub factor_blocks: usize,
}

/// Why an edge or an optimisation was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PoseGraphError {
    #[error("edge refers to node {0}, which does not exist")]
    UnknownNode(usize),
    #[error("edge from a node to itself")]
    SelfLoop,
    #[error("edge measurement or information is not finite")]
    NotFinite,
    #[error("edge information is not symmetric positive definite")]
    BadInformation,
    #[error("node pose is not finite")]
    BadNode,
    #[error("invalid optimiser setting {0}")]
    InvalidConfig(&'static str),
    #[error("the linear system is singular: a node is not connected to the first node")]
    Singular,
}

/// The pose graph; node 0 is the fixed anchor.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseGraph {
    nodes: Vec<Pose2>,
    edges: Vec<Edge>,
}

/// Rotation of (x, y, θ) by θ about the z axis.
pub(super) fn rotation(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The error of an edge, eᵢⱼ = t2v(z⁻¹ · (xᵢ⁻¹ · xⱼ)), and its Jacobians wrt xᵢ and xⱼ.
fn edge_error(xi: &Pose2, xj: &Pose2, z: &Pose2) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let (si, ci) = xi.theta.sin_cos();
    let (sz, cz) = z.theta.sin_cos();
    let (dx, dy) = (xj.x - xi.x, xj.y - xi.y);
    // Rᵢᵀ (tⱼ − tᵢ)
    let (lx, ly) = (ci * dx + si * dy, -si * dx + ci * dy);
    let (ex, ey) = (lx - z.x, ly - z.y);
    let e = Vector3::new(
        cz * ex + sz * ey,
        -sz * ex + cz * ey,
        wrap_angle(xj.theta - xi.theta - z.theta),
    );
    // Rzᵀ Rᵢᵀ
    let (c, s) = (cz * ci - sz * si, cz * si + sz * ci);
    let rt = nalgebra::Matrix2::new(c, s, -s, c);
    // d(Rᵢᵀ)/dθᵢ (tⱼ − tᵢ) = (ly, −lx), rotated by Rzᵀ.
    let (gx, gy) = (ly, -lx);
    let dtheta = Vector3::new(cz * gx + sz * gy, -sz * gx + cz * gy, -1.0);
    let mut a = Matrix3::zeros();
    a.fixed_view_mut::<2, 2>(0, 0).copy_from(&(-rt));
    a.set_column(2, &dtheta);
    let mut b = Matrix3::zeros();
    b.fixed_view_mut::<2, 2>(0, 0).copy_from(&rt);
    b[(2, 2)] = 1.0;
    (e, a, b)
}

impl PoseGraph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a node with an initial pose; returns its index.
    pub fn add_node(&mut self, pose: Pose2) -> Result<usize, PoseGraphError> {
        if !pose.is_finite() {
            return Err(PoseGraphError::BadNode);
        }
        self.nodes.push(pose);
        Ok(self.nodes.len() - 1)
    }

    /// Adds an edge after checking its nodes and its information; returns its index.
    pub fn add_edge(&mut self, edge: Edge) -> Result<usize, PoseGraphError> {
        for n in [edge.from, edge.to] {
            if n >= self.nodes.len() {
                return Err(PoseGraphError::UnknownNode(n));
            }
        }
        if edge.from == edge.to {
            return Err(PoseGraphError::SelfLoop);
        }
        if !edge.measurement.is_finite() || edge.information.iter().any(|v| !v.is_finite()) {
            return Err(PoseGraphError::NotFinite);
        }
        let info = edge.information;
        if (info - info.transpose()).abs().max() > 1e-9 * info.abs().max().max(1.0)
            || info.cholesky().is_none()
        {
            return Err(PoseGraphError::BadInformation);
        }
        self.edges.push(edge);
        Ok(self.edges.len() - 1)
    }

    /// The node poses.
    pub fn nodes(&self) -> &[Pose2] {
        &self.nodes
    }

    /// The edges.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Replaces a node's pose (e.g. to re-seed a fragment).
    pub fn set_node(&mut self, index: usize, pose: Pose2) -> Result<(), PoseGraphError> {
        if !pose.is_finite() {
            return Err(PoseGraphError::BadNode);
        }
        *self
            .nodes
            .get_mut(index)
            .ok_or(PoseGraphError::UnknownNode(index))? = pose;
        Ok(())
    }

    fn kernel(&self, cfg: &OptimizerConfig, kind: EdgeKind) -> RobustKernel {
        match kind {
            EdgeKind::Odometry => cfg.odometry_kernel,
            EdgeKind::Loop => cfg.loop_kernel,
        }
    }

    /// Total robust cost and per-edge weights at `nodes`. With `fixed`, loop edges keep the
    /// given weights and contribute their weighted squared error.
    fn cost(
        &self,
        nodes: &[Pose2],
        cfg: &OptimizerConfig,
        fixed: Option<&[f64]>,
    ) -> (f64, Vec<f64>) {
        let mut total = 0.0;
        let weights = self
            .edges
            .iter()
            .enumerate()
            .map(|(k, e)| {
                let (err, _, _) = edge_error(&nodes[e.from], &nodes[e.to], &e.measurement);
                let s = (err.transpose() * e.information * err)[(0, 0)];
                let (rho, w) = match (fixed, e.kind) {
                    (Some(f), EdgeKind::Loop) => (f[k] * s, f[k]),
                    _ => self.kernel(cfg, e.kind).apply(s),
                };
                total += rho;
                w
            })
            .collect();
        (total, weights)
    }

    /// Whether every node is reachable from node 0 over the edges.
    fn connected_to_anchor(&self) -> bool {
        let n = self.nodes.len();
        let mut adj = vec![Vec::new(); n];
        for e in &self.edges {
            adj[e.from].push(e.to);
            adj[e.to].push(e.from);
        }
        let mut seen = vec![false; n];
        let mut stack = vec![0];
        seen[0] = true;
        while let Some(v) = stack.pop() {
            for &w in &adj[v] {
                if !seen[w] {
                    seen[w] = true;
                    stack.push(w);
                }
            }
        }
        seen.iter().all(|&s| s)
    }

    /// Squared Mahalanobis error of each loop edge against the odometry chain between its
    /// nodes, with the chain's propagated covariance added to the edge's: a loop that agrees
    /// with odometry up to the odometry's own drift scores ≈ 3, a wrong one far more. Edges
    /// without a chain of consecutive odometry edges (and non-loop edges) get `None`.
    fn loop_consistency(&self) -> Vec<Option<f64>> {
        let chain = OdometryChain::new(self);
        self.edges
            .iter()
            .map(|e| {
                if e.kind != EdgeKind::Loop {
                    return None;
                }
                let (lo, hi) = (e.from.min(e.to), e.from.max(e.to));
                let (t, cov) = chain.between(lo, hi)?;
                // The chain's prediction of the edge, in the edge's direction.
                let (pred, cov) = if e.from == lo {
                    (t, cov)
                } else {
                    // The inverse (−Rᵀt, −θ) maps the covariance through its Jacobian.
                    let (s, c) = t.theta.sin_cos();
                    let ji = Matrix3::new(
                        -c,
                        -s,
                        s * t.x - c * t.y,
                        s,
                        -c,
                        c * t.x + s * t.y,
                        0.0,
                        0.0,
                        -1.0,
                    );
                    (t.inverse(), ji * cov * ji.transpose())
                };
                let (err, _, _) = edge_error(&Pose2::identity(), &pred, &e.measurement);
                let r = rotation(e.measurement.theta).transpose();
                let combined = e.information.try_inverse()? + r * cov * r.transpose();
                let inv = combined.try_inverse()?;
                Some((err.transpose() * inv * err)[(0, 0)])
            })
            .collect()
    }

    /// Optimises the node poses in place (node 0 fixed). Every node must be connected to
    /// node 0 through edges. With the DCS kernel, a first pass weighs each loop edge by its
    /// agreement with the odometry chain (so a correct loop far from the dead-reckoned guess is
    /// not suppressed), then a second pass re-weighs all loop edges on their own error.
    pub fn optimize(&mut self, cfg: &OptimizerConfig) -> Result<OptimizeReport, PoseGraphError> {
        if !(cfg.loop_kernel.is_valid() && cfg.odometry_kernel.is_valid()) {
            return Err(PoseGraphError::InvalidConfig("robust kernel parameter"));
        }
        if !(cfg.relative_tolerance.is_finite() && cfg.relative_tolerance >= 0.0) {
            return Err(PoseGraphError::InvalidConfig("relative_tolerance"));
        }
        let n = self.nodes.len();
        let (initial_cost, weights) = self.cost(&self.nodes, cfg, None);
        if n <= 1 || self.edges.is_empty() {
            return Ok(OptimizeReport {
                iterations: 0,
                initial_cost,
                final_cost: initial_cost,
                converged: true,
                edge_weights: weights,
                factor_blocks: 0,
            });
        }
        if !self.connected_to_anchor() {
            return Err(PoseGraphError::Singular);
        }
        // Free blocks are nodes 1..n (block index = node − 1).
        let couplings: Vec<(usize, usize)> = self
            .edges
            .iter()
            .filter(|e| e.from != 0 && e.to != 0)
            .map(|e| (e.from - 1, e.to - 1))
            .collect();
        let sym = Symbolic::new(n - 1, &couplings);
        let mut iterations = 0;
        if matches!(cfg.loop_kernel, RobustKernel::Dcs { .. }) {
            let chi = self.loop_consistency();
            // Odometry information is often over-confident (biases): rescale the chain's
            // consistency so that the lower-median loop scores 3 (its expected value), which
            // keeps a minority of wrong loops far out.
            let mut known: Vec<f64> = chi.iter().flatten().copied().collect();
            known.sort_by(f64::total_cmp);
            let scale = known
                .get(known.len().saturating_sub(1) / 2)
                .map_or(1.0, |m| (m / 3.0).max(1.0));
            let gate = RobustKernel::Dcs {
                phi: LOOP_GATE_CHI2,
            };
            let fixed: Vec<f64> = self
                .edges
                .iter()
                .zip(&chi)
                .map(|(e, c)| match c {
                    Some(c) => gate.apply(c / scale).1,
                    None => cfg.loop_kernel.apply(self.edge_chi2(e, &self.nodes).2).1,
                })
                .collect();
            let (it, _) = self.run_lm(&sym, cfg, Some(&fixed), cfg.max_iterations)?;
            iterations += it;
        }
        let (it, converged) = self.run_lm(&sym, cfg, None, cfg.max_iterations)?;
        iterations += it;
        let (final_cost, edge_weights) = self.cost(&self.nodes, cfg, None);
        Ok(OptimizeReport {
            iterations,
            initial_cost,
            final_cost,
            converged,
            edge_weights,
            factor_blocks: sym.factor_blocks(),
        })
    }

    fn edge_chi2(
        &self,
        e: &Edge,
        nodes: &[Pose2],
    ) -> (Vector3<f64>, (Matrix3<f64>, Matrix3<f64>), f64) {
        let (err, a, b) = edge_error(&nodes[e.from], &nodes[e.to], &e.measurement);
        let s = (err.transpose() * e.information * err)[(0, 0)];
        (err, (a, b), s)
    }

    /// Levenberg-Marquardt with iteratively re-weighted edges (or fixed loop weights).
    fn run_lm(
        &mut self,
        sym: &Symbolic,
        cfg: &OptimizerConfig,
        fixed: Option<&[f64]>,
        max_iterations: usize,
    ) -> Result<(usize, bool), PoseGraphError> {
        let n = self.nodes.len();
        let (mut cost, mut weights) = self.cost(&self.nodes, cfg, fixed);
        let mut lambda = 1e-6;
        let mut iterations = 0;
        let mut converged = false;
        while iterations < max_iterations {
            iterations += 1;
            let mut h = BlockMatrix::zeros(sym);
            let mut g = vec![Vector3::zeros(); n - 1];
            for (e, w) in self.edges.iter().zip(&weights) {
                let (err, (a, b), _) = self.edge_chi2(e, &self.nodes);
                let omega = e.information * *w;
                let (i, j) = (e.from, e.to);
                if i != 0 {
                    h.add_diag(i - 1, &(a.transpose() * omega * a));
                    g[i - 1] += a.transpose() * omega * err;
                }
                if j != 0 {
                    h.add_diag(j - 1, &(b.transpose() * omega * b));
                    g[j - 1] += b.transpose() * omega * err;
                }
                if i != 0 && j != 0 && !h.add_off(i - 1, j - 1, &(a.transpose() * omega * b)) {
                    return Err(PoseGraphError::Singular);
                }
            }
            let rhs: Vec<Vector3<f64>> = g.iter().map(|v| -v).collect();
            let mut accepted = false;
            for _ in 0..10 {
                let mut damped = h.clone();
                damped.damp(lambda, 1e-9);
                let Some(delta) = damped.solve(&rhs) else {
                    lambda *= 10.0;
                    continue;
                };
                let mut trial = self.nodes.clone();
                for (k, d) in delta.iter().enumerate() {
                    let p = &mut trial[k + 1];
                    *p = Pose2::new(p.x + d.x, p.y + d.y, p.theta + d.z);
                }
                let (trial_cost, trial_weights) = self.cost(&trial, cfg, fixed);
                if trial_cost.is_finite() && trial_cost <= cost {
                    let decrease = cost - trial_cost;
                    let old = cost;
                    self.nodes = trial;
                    weights = trial_weights;
                    cost = trial_cost;
                    lambda = (lambda / 10.0).max(1e-12);
                    accepted = true;
                    converged = decrease <= cfg.relative_tolerance * old.max(1e-300);
                    break;
                }
                lambda *= 10.0;
            }
            if !accepted {
                // No damped step lowers the cost: a minimum within numerical precision.
                converged = true;
            }
            if converged {
                break;
            }
        }
        Ok((iterations, converged))
    }
}

#[cfg(test)]
mod tests;
