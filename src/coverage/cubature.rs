//! Adaptive cubature on triangles for densities without a closed form.
//!
//! Each triangle is mapped from the unit square by the collapsed (Duffy) map
//! q(u, v) = A + u (B − A) + u v (C − B), whose Jacobian is u·2|area|, and integrated with the
//! tensor 15-point Kronrod rule; the tensor 7-point Gauss rule on the same nodes gives the
//! embedded error estimate |Kronrod − Gauss| (pessimistic: it is the error of the weaker
//! rule). The triangle with the largest error is split into four at its edge midpoints until
//! the summed estimates meet the tolerance (global adaptivity).

use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::{Point2, Vector2};

use super::density::{Density, Triangle, checked_value, signed_area2};
use super::moments::{Moments, from_local_sums};
use super::quadrature::{ROUNDOFF_FLOOR, kronrod_rule};
use crate::error::{Error, Result};

/// Most triangles kept alive (each split adds three).
const MAX_REGIONS: usize = 4000;

#[derive(Clone, Copy)]
struct Region {
    tri: Triangle,
    value: [f64; 4],
    abs: [f64; 4],
    err: [f64; 4],
    key: f64,
}

impl PartialEq for Region {
    fn eq(&self, other: &Self) -> bool {
        self.key.total_cmp(&other.key) == Ordering::Equal
    }
}
impl Eq for Region {}
impl PartialOrd for Region {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Region {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key.total_cmp(&other.key)
    }
}

thread_local! {
    // Reused across calls so that the hot path does not allocate once warmed up.
    static HEAP: RefCell<BinaryHeap<Region>> = const { RefCell::new(BinaryHeap::new()) };
}

/// Applies the tensor Kronrod/Gauss pair to φ·(1, dx, dy, |d|²), d = q − origin.
fn apply<D: Density + ?Sized>(density: &D, tri: &Triangle, origin: &Point2<f64>) -> Result<Region> {
    let [a, b, c] = *tri;
    let jac = signed_area2(tri).abs();
    let (ab, bc) = (b - a, c - b);
    let rule = kronrod_rule();
    let mut kron = [0.0; 4];
    let mut gauss = [0.0; 4];
    let mut abs = [0.0; 4];
    for &(xu, wku, wgu) in &rule {
        let u = 0.5 * (1.0 + xu);
        let row = a + ab * u;
        let (wku, wgu) = (0.5 * wku * u, 0.5 * wgu * u);
        for &(xv, wkv, wgv) in &rule {
            let v = 0.5 * (1.0 + xv);
            let q = row + bc * (u * v);
            let f = checked_value(density, &q)?;
            let d: Vector2<f64> = q - origin;
            let vals = [f, f * d.x, f * d.y, f * d.norm_squared()];
            let wk = wku * 0.5 * wkv;
            let wg = wgu * 0.5 * wgv;
            for k in 0..4 {
                kron[k] += wk * vals[k];
                gauss[k] += wg * vals[k];
                abs[k] += wk * vals[k].abs();
            }
        }
    }
    let mut value = [0.0; 4];
    let mut err = [0.0; 4];
    for k in 0..4 {
        value[k] = kron[k] * jac;
        abs[k] *= jac;
        err[k] = ((kron[k] - gauss[k]) * jac).abs();
    }
    Ok(Region {
        tri: *tri,
        value,
        abs,
        err,
        key: 0.0,
    })
}

/// Moments of `density` over one triangle by global adaptive cubature (see the module docs).
///
/// Converged when, for each of the mass, the two first-moment components and the second
/// moment (all about the triangle's vertex average o), the summed error estimate is at most
/// `rel_tol` times the integral of its absolute integrand, or of the mass times L (first
/// moment) or L² (second moment), L the triangle's longest side, whichever is larger.
pub(crate) fn triangle_moments<D: Density + ?Sized>(
    density: &D,
    tri: &Triangle,
    rel_tol: f64,
) -> Result<Moments> {
    if signed_area2(tri) == 0.0 {
        return Ok(Moments::zero());
    }
    HEAP.with(|cell| match cell.try_borrow_mut() {
        Ok(mut heap) => adapt(density, tri, rel_tol, &mut heap),
        // Re-entered from inside a density's `value`: use a fresh heap.
        Err(_) => adapt(density, tri, rel_tol, &mut BinaryHeap::new()),
    })
}

fn adapt<D: Density + ?Sized>(
    density: &D,
    tri: &Triangle,
    rel_tol: f64,
    heap: &mut BinaryHeap<Region>,
) -> Result<Moments> {
    heap.clear();
    let origin = Point2::from((tri[0].coords + tri[1].coords + tri[2].coords) / 3.0);
    let l = (tri[0] - tri[1])
        .norm()
        .max((tri[1] - tri[2]).norm())
        .max((tri[2] - tri[0]).norm());
    let scales = [1.0, l, l, l * l];
    let tol = rel_tol.max(ROUNDOFF_FLOOR);
    let root = apply(density, tri, &origin)?;
    // Fixed reference sizes from the first estimate rank the regions.
    let mut reference = [0.0; 4];
    for k in 0..4 {
        reference[k] = root.abs[k].max(scales[k] * root.abs[0]);
    }
    let key = |r: &Region| {
        (0..4)
            .map(|k| {
                if reference[k] > 0.0 {
                    r.err[k] / reference[k]
                } else {
                    r.err[k]
                }
            })
            .fold(0.0, f64::max)
    };
    let mut total = root;
    let mut first = root;
    first.key = key(&root);
    heap.push(first);
    loop {
        let converged =
            (0..4).all(|k| total.err[k] <= tol * total.abs[k].max(scales[k] * total.abs[0]));
        if converged {
            break;
        }
        if heap.len() + 3 > MAX_REGIONS {
            heap.clear();
            return Err(Error::NoConvergence {
                what: "adaptive triangle cubature".into(),
                reason: format!(
                    "relative tolerance {rel_tol:e} not reached with {MAX_REGIONS} triangles"
                ),
            });
        }
        let Some(worst) = heap.pop() else { break };
        let [a, b, c] = worst.tri;
        let (ab, bc, ca) = (
            Point2::from((a.coords + b.coords) * 0.5),
            Point2::from((b.coords + c.coords) * 0.5),
            Point2::from((c.coords + a.coords) * 0.5),
        );
        for k in 0..4 {
            total.value[k] -= worst.value[k];
            total.abs[k] -= worst.abs[k];
            total.err[k] -= worst.err[k];
        }
        for child in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [bc, ca, ab]] {
            let mut r = apply(density, &child, &origin)?;
            r.key = key(&r);
            for k in 0..4 {
                total.value[k] += r.value[k];
                total.abs[k] += r.abs[k];
                total.err[k] += r.err[k];
            }
            heap.push(r);
        }
    }
    // Re-sum from the leaves rather than trust the running totals' rounding.
    let mut value = [0.0; 4];
    for r in heap.iter() {
        for k in 0..4 {
            value[k] += r.value[k];
        }
    }
    heap.clear();
    from_local_sums(origin, value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coverage::FnDensity;

    #[test]
    fn polynomial_moments_are_exact() {
        // φ = x² y over the triangle (0,0), (1,0), (0,1): ∫xᵃyᵇ = a!·b!/(a+b+2)!, so
        // ∫x²y = 1/60, ∫x³y = 1/120, ∫x²y² = 1/180.
        let phi = FnDensity::new(|q: &Point2<f64>| q.x * q.x * q.y.abs());
        let t = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
        ];
        let m = triangle_moments(&phi, &t, 1e-12).unwrap();
        assert!((m.mass() - 1.0 / 60.0).abs() < 1e-15);
        assert!((m.first_moment().x - 1.0 / 120.0).abs() < 1e-15);
        assert!((m.first_moment().y - 1.0 / 180.0).abs() < 1e-15);
    }

    #[test]
    fn negative_density_is_an_error() {
        let phi = FnDensity::new(|q: &Point2<f64>| q.x - 0.5);
        let t = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
        ];
        assert!(matches!(
            triangle_moments(&phi, &t, 1e-8),
            Err(Error::InvalidDensity { .. })
        ));
        let nan = FnDensity::new(|_: &Point2<f64>| f64::NAN);
        assert!(matches!(
            triangle_moments(&nan, &t, 1e-8),
            Err(Error::InvalidDensity { .. })
        ));
    }
}
