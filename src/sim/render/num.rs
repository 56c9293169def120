//! Exact replacements for `f64::floor` that avoid a libm call on baseline x86-64 (no SSE4.1),
//! for the per-pixel cell lookups and texture lattices.

/// Largest magnitude below which an `f64` may have a fractional part worth truncating.
const EXACT_LIMIT: f64 = 4.5e15;

/// `x.floor()` (bit for bit except that −0.0 floors to +0.0) and `x.floor() as i64`, from one
/// conversion (each `as i64` is a conversion with saturation fix-ups).
#[inline]
pub fn floor_int(x: f64) -> (f64, i64) {
    if x.abs() < EXACT_LIMIT {
        let i = x as i64;
        let t = i as f64;
        if t > x { (t - 1.0, i - 1) } else { (t, i) }
    } else {
        let f = x.floor();
        (f, f as i64)
    }
}

/// The cell `floor(v)` of a coordinate in cell units, if it lies in `0..n` (`n` below 2³¹).
/// Converts through `i32` and compares integers: the unsigned conversions both ways take a
/// dozen instructions each on x86-64, and from 0 on truncation is the floor.
#[inline]
pub fn cell_index(v: f64, n: usize) -> Option<usize> {
    let i = v as i32 as usize;
    (v >= 0.0 && i < n).then_some(i)
}

/// `x.powi(n)` by the same square-and-multiply sequence as the runtime's `__powidf2`, so bit
/// for bit equal, but inlined instead of a library call.
#[inline]
pub fn powi(mut x: f64, n: i32) -> f64 {
    let mut m = n.unsigned_abs();
    let mut y = if m % 2 == 1 { x } else { 1.0 };
    loop {
        m >>= 1;
        if m == 0 {
            break;
        }
        x *= x;
        if m % 2 == 1 {
            y *= x;
        }
    }
    if n < 0 { 1.0 / y } else { y }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powi_matches_the_library() {
        for x in [0.0, 0.3, 0.871_234_5, 0.999_9, 1.7, -0.6] {
            for n in [0, 1, 2, 7, 30, 40, 50, 80, 90, -3] {
                assert_eq!(powi(x, n).to_bits(), x.powi(n).to_bits(), "{x}^{n}");
            }
        }
    }

    #[test]
    fn floor_int_matches_floor_and_the_cast() {
        for x in [
            -3.5,
            -3.0,
            -2.999_999,
            -0.25,
            -1e-300,
            -0.0,
            0.0,
            0.25,
            1.0,
            2.5,
            7.999_999_9,
            1e15,
            -1e15,
            1e17,
            -1e17,
            1e300,
        ] {
            let (f, i) = floor_int(x);
            assert_eq!(f, x.floor(), "{x}");
            assert_eq!(i, x.floor() as i64, "{x}");
        }
        let (f, i) = floor_int(f64::NAN);
        assert!(f.is_nan());
        assert_eq!(i, 0);
    }

    #[test]
    fn cell_index_is_floor_within_bounds() {
        assert_eq!(cell_index(2.7, 3), Some(2));
        assert_eq!(cell_index(3.0, 3), None);
        assert_eq!(cell_index(-0.1, 3), None);
        assert_eq!(cell_index(0.0, 3), Some(0));
        assert_eq!(cell_index(f64::NAN, 3), None);
        assert_eq!(cell_index(2.999_999_9, 3), Some(2));
        assert_eq!(cell_index(1e300, 3), None);
        assert_eq!(cell_index(-0.0, 3), Some(0));
    }
}
