//! Evaluation: TUM trajectory files, time association, ATE and RPE (TUM- and evo-exact),
//! change-detection and kidnap scoring, mask quality and place-recognition recall, SVG plots.

mod align;
mod associate;
mod ate;
mod changes;
mod error;
mod kidnaps;
mod masks;
mod plot;
mod relation;
mod retrieval;
mod rpe;
mod scenario;
mod stats;
mod trajectory;

pub use crate::geometry::Similarity;
pub use align::{Alignment, fit, umeyama};
pub use associate::{
    AssociationMethod, AssociationOptions, Matched, associate, associate_evo, associate_tum,
};
pub use ate::{AteOptions, AteResult, ate, ate_matched};
pub use changes::{CHANGE_MATCH_RADIUS_M, ChangeMatch, ChangeScore, PlanarPoint, score_changes};
pub use error::EvalError;
pub use kidnaps::{EngineFrame, KidnapCriteria, KidnapOutcome, KidnapScore, score_kidnaps};
pub use masks::MaskCounts;
pub use plot::ate_svg;
pub use relation::{Relation, rotation_angle};
pub use retrieval::RecallAtK;
pub use rpe::{
    DeltaUnit, PairSelection, RpeOptions, RpeResult, evo_pairs, rpe, rpe_all_deltas_mean,
};
pub use scenario::{ScenarioRun, ScenarioScore, ScenarioTruthPoints, score_scenario};
pub use stats::ErrorStats;
pub use trajectory::{MalformedLines, TimedPose, Trajectory, TrajectoryError};
