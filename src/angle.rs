//! Angle wrapping.

use std::f64::consts::{PI, TAU};

/// Wraps an angle in radians to $(-\pi, \pi]$.
///
/// Headings, bearings and heading errors throughout the crate use this convention. Also
/// re-exported as `estimation::wrap_angle`.
/// A non-finite input gives a non-finite output.
///
/// ```
/// use coverage_control::wrap_angle;
/// use std::f64::consts::PI;
///
/// assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
/// assert_eq!(wrap_angle(-PI), PI);
/// ```
pub fn wrap_angle(angle: f64) -> f64 {
    if angle > -PI && angle <= PI {
        return angle;
    }
    let r = angle.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stays_in_half_open_interval() {
        for k in -2000..=2000 {
            let a = f64::from(k) * 0.013 - 1.7;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            // Same direction.
            assert!((w.sin() - a.sin()).abs() < 1e-9 && (w.cos() - a.cos()).abs() < 1e-9);
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(0.0), 0.0);
        assert_eq!(wrap_angle(-1e-20), -1e-20);
    }
}
