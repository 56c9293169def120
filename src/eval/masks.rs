//! Quality of a binary mask against a ground-truth mask: pixel counts pooled over any number of
//! frames, and precision, recall and IoU from them.

use super::EvalError;
use serde::Serialize;

/// Confusion counts of a predicted mask against the truth (any non-zero byte counts as set).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct MaskCounts {
    pub true_pos: u64,
    pub false_pos: u64,
    pub false_neg: u64,
    pub true_neg: u64,
}

impl MaskCounts {
    /// Adds one frame: `predicted` and `truth` are row-major masks of the same size.
    pub fn add(&mut self, predicted: &[u8], truth: &[u8]) -> Result<(), EvalError> {
        if predicted.len() != truth.len() {
            return Err(EvalError::invalid(
                "mask",
                format!(
                    "predicted mask has {} pixels, the truth {}",
                    predicted.len(),
                    truth.len()
                ),
            ));
        }
        for (&p, &t) in predicted.iter().zip(truth) {
            match (p != 0, t != 0) {
                (true, true) => self.true_pos += 1,
                (true, false) => self.false_pos += 1,
                (false, true) => self.false_neg += 1,
                (false, false) => self.true_neg += 1,
            }
        }
        Ok(())
    }

    /// All pixels counted.
    pub fn pixels(&self) -> u64 {
        self.true_pos + self.false_pos + self.false_neg + self.true_neg
    }

    /// TP / (TP + FP); `None` when nothing was predicted.
    pub fn precision(&self) -> Option<f64> {
        ratio(self.true_pos, self.true_pos + self.false_pos)
    }

    /// TP / (TP + FN); `None` when the truth is empty.
    pub fn recall(&self) -> Option<f64> {
        ratio(self.true_pos, self.true_pos + self.false_neg)
    }

    /// TP / (TP + FP + FN); `None` when both masks are empty.
    pub fn iou(&self) -> Option<f64> {
        ratio(
            self.true_pos,
            self.true_pos + self.false_pos + self.false_neg,
        )
    }

    /// Fraction of all pixels that were predicted; `None` before any pixel.
    pub fn predicted_fraction(&self) -> Option<f64> {
        ratio(self.true_pos + self.false_pos, self.pixels())
    }

    /// Fraction of all pixels set in the truth; `None` before any pixel.
    pub fn truth_fraction(&self) -> Option<f64> {
        ratio(self.true_pos + self.false_neg, self.pixels())
    }
}

fn ratio(a: u64, b: u64) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_pool_over_frames_and_give_precision_recall_iou() {
        let mut c = MaskCounts::default();
        c.add(&[255, 255, 0, 0], &[255, 0, 255, 0]).unwrap();
        c.add(&[1, 0, 0, 0], &[1, 0, 0, 0]).unwrap();
        assert_eq!(
            c,
            MaskCounts {
                true_pos: 2,
                false_pos: 1,
                false_neg: 1,
                true_neg: 4
            }
        );
        assert_eq!(c.precision(), Some(2.0 / 3.0));
        assert_eq!(c.recall(), Some(2.0 / 3.0));
        assert_eq!(c.iou(), Some(0.5));
        assert_eq!(c.predicted_fraction(), Some(3.0 / 8.0));
        assert_eq!(c.truth_fraction(), Some(3.0 / 8.0));
    }

    #[test]
    fn empty_masks_have_no_ratio_and_sizes_must_match() {
        let mut c = MaskCounts::default();
        assert_eq!(c.predicted_fraction(), None);
        c.add(&[0, 0], &[0, 0]).unwrap();
        assert_eq!((c.precision(), c.recall(), c.iou()), (None, None, None));
        assert_eq!(c.predicted_fraction(), Some(0.0));
        assert!(c.add(&[0], &[0, 0]).is_err());
        assert_eq!(c.pixels(), 2, "a refused frame adds nothing");
    }
}
