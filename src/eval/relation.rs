//! Which part of a pose error is measured: the translation, or the rotation angle.

use super::EvalError;
use crate::geometry::Pose3;
use nalgebra::UnitQuaternion;
use std::str::FromStr;

/// The scalar taken from each error pose (evo's `--pose_relation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Relation {
    /// Length of the translation, metres (evo `trans_part`).
    #[default]
    Translation,
    /// Rotation angle in degrees (evo `angle_deg`).
    AngleDeg,
    /// Rotation angle in radians (evo `angle_rad`).
    AngleRad,
}

impl Relation {
    /// The scalar error of an error pose.
    pub fn of(&self, error: &Pose3) -> f64 {
        match self {
            Self::Translation => error.translation.vector.norm(),
            Self::AngleRad => rotation_angle(&error.rotation),
            Self::AngleDeg => rotation_angle(&error.rotation).to_degrees(),
        }
    }

    /// The unit printed next to the numbers.
    pub fn unit(&self) -> &'static str {
        match self {
            Self::Translation => "m",
            Self::AngleDeg => "deg",
            Self::AngleRad => "rad",
        }
    }

    /// evo's wording of the relation, for titles.
    pub fn describe(&self) -> &'static str {
        match self {
            Self::Translation => "translation part",
            Self::AngleDeg | Self::AngleRad => "rotation angle",
        }
    }
}

impl FromStr for Relation {
    type Err = EvalError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "trans" | "trans_part" | "translation" => Ok(Self::Translation),
            "angle-deg" | "angle_deg" => Ok(Self::AngleDeg),
            "angle-rad" | "angle_rad" => Ok(Self::AngleRad),
            other => Err(EvalError::invalid(
                "relation",
                format!("`{other}` is not one of trans, angle-deg, angle-rad"),
            )),
        }
    }
}

/// The angle of a rotation in [0, π], accurate for small angles too (2·atan2(|v|, |w|)).
pub fn rotation_angle(q: &UnitQuaternion<f64>) -> f64 {
    let q = q.quaternion();
    2.0 * q.imag().norm().atan2(q.scalar().abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, Vector3};

    #[test]
    fn angle_and_translation_of_an_error_pose() {
        let e = Pose3::from_parts(
            Translation3::new(3.0, 4.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -0.25),
        );
        assert_eq!(Relation::Translation.of(&e), 5.0);
        assert!((Relation::AngleRad.of(&e) - 0.25).abs() < 1e-15);
        assert!((Relation::AngleDeg.of(&e) - 0.25f64.to_degrees()).abs() < 1e-12);
        let tiny = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1e-9);
        assert!((rotation_angle(&tiny) - 1e-9).abs() < 1e-22);
        let half = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
        assert!((rotation_angle(&half) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn names_parse() {
        assert_eq!("angle_deg".parse::<Relation>().unwrap(), Relation::AngleDeg);
        assert!("full".parse::<Relation>().is_err());
    }
}
