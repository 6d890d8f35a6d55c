//! One-dimensional adaptive Gauss–Kronrod quadrature (7-point Gauss, 15-point Kronrod) for
//! small vector-valued integrands, without heap allocation.
//!
//! No crate at the project's minimum Rust version offers an allocation-free, vector-valued
//! adaptive rule (the scalar ones would evaluate the expensive integrand once per component),
//! hence this small driver over the classical 15-point Kronrod table.

use crate::error::{Error, Result};

/// Kronrod abscissae on [-1, 1], non-negative half, largest first; the last is the centre.
pub(crate) const KRONROD_NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];

/// Kronrod weights matching [`KRONROD_NODES`].
pub(crate) const KRONROD_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];

/// Weights of the embedded 7-point Gauss rule, on the odd-indexed Kronrod nodes 1, 3, 5, 7.
pub(crate) const GAUSS_WEIGHTS: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The 15 Kronrod nodes on [-1, 1] with their Kronrod weight and Gauss weight (0 off the
/// Gauss nodes), in increasing order.
pub(crate) fn kronrod_rule() -> [(f64, f64, f64); 15] {
    let mut rule = [(0.0, 0.0, 0.0); 15];
    for k in 0..8 {
        let gauss = if k % 2 == 1 {
            GAUSS_WEIGHTS[k / 2]
        } else {
            0.0
        };
        rule[k] = (-KRONROD_NODES[k], KRONROD_WEIGHTS[k], gauss);
        rule[14 - k] = (KRONROD_NODES[k], KRONROD_WEIGHTS[k], gauss);
    }
    rule
}

/// Most intervals the adaptive driver keeps before giving up.
const MAX_INTERVALS: usize = 64;

/// Relative size of the rounding floor under which an error estimate counts as converged.
pub(crate) const ROUNDOFF_FLOOR: f64 = 50.0 * f64::EPSILON;

#[derive(Clone, Copy)]
struct Piece<const N: usize> {
    a: f64,
    b: f64,
    value: [f64; N],
    abs: [f64; N],
    err: [f64; N],
}

fn apply_rule<const N: usize, F>(f: &mut F, a: f64, b: f64) -> Result<Piece<N>>
where
    F: FnMut(f64) -> Result<[f64; N]>,
{
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut kron = [0.0; N];
    let mut gauss = [0.0; N];
    let mut abs = [0.0; N];
    for (x, wk, wg) in kronrod_rule() {
        let fx = f(mid + half * x)?;
        for c in 0..N {
            kron[c] += wk * fx[c];
            gauss[c] += wg * fx[c];
            abs[c] += wk * fx[c].abs();
        }
    }
    let mut value = [0.0; N];
    let mut err = [0.0; N];
    for c in 0..N {
        value[c] = kron[c] * half;
        abs[c] *= half.abs();
        err[c] = ((kron[c] - gauss[c]) * half).abs();
    }
    Ok(Piece {
        a,
        b,
        value,
        abs,
        err,
    })
}

/// ∫ₐᵇ f for a vector-valued `f`, by global adaptive bisection.
///
/// Stops when, for every component c, the summed error estimate |Kronrod − Gauss| is at most
/// `rel_tol` (or the rounding floor) times the reference size max(∫|f_c|, `scales[c]`·∫|f_0|):
/// the error is controlled relative to each component's integrand, and a component that
/// cancels to nearly nothing (a first moment about a point near the centroid) is measured
/// against the mass (component 0) times a length scale instead of its own rounding noise.
/// Fails with [`Error::NoConvergence`] when that needs more than 64 intervals; integrand
/// errors are passed on.
pub(crate) fn integrate<const N: usize, F>(
    f: F,
    a: f64,
    b: f64,
    rel_tol: f64,
    scales: [f64; N],
) -> Result<[f64; N]>
where
    F: FnMut(f64) -> Result<[f64; N]>,
{
    integrate_with_error(f, a, b, rel_tol, scales).map(|(value, _, _)| value)
}

/// [`integrate`], also returning the summed error estimates and integrals of |f| per
/// component.
pub(crate) fn integrate_with_error<const N: usize, F>(
    f: F,
    a: f64,
    b: f64,
    rel_tol: f64,
    scales: [f64; N],
) -> Result<Integrals<N>>
where
    F: FnMut(f64) -> Result<[f64; N]>,
{
    adapt(f, a, b, rel_tol, scales).map_err(|failure| match failure {
        Failure::Integrand(e) => e,
        Failure::Stalled => Error::NoConvergence {
            what: "adaptive Gauss–Kronrod quadrature".into(),
            reason: format!(
                "relative tolerance {rel_tol:e} not reached with {MAX_INTERVALS} intervals"
            ),
        },
    })
}

/// [`integrate_with_error`] for a caller with another route to fall back on: `None` where
/// it would fail, and nothing allocated for the error.
pub(crate) fn try_integrate_with_error<const N: usize, F>(
    f: F,
    a: f64,
    b: f64,
    rel_tol: f64,
    scales: [f64; N],
) -> Option<Integrals<N>>
where
    F: FnMut(f64) -> Result<[f64; N]>,
{
    adapt(f, a, b, rel_tol, scales).ok()
}

/// The integrals, their error estimates and the integrals of |f|, per component.
type Integrals<const N: usize> = ([f64; N], [f64; N], [f64; N]);

/// Why [`adapt`] stopped without an answer.
enum Failure {
    /// The integrand failed.
    Integrand(Error),
    /// The tolerance needs more than [`MAX_INTERVALS`] intervals.
    Stalled,
}

/// The bisection behind [`integrate_with_error`].
fn adapt<const N: usize, F>(
    mut f: F,
    a: f64,
    b: f64,
    rel_tol: f64,
    scales: [f64; N],
) -> std::result::Result<Integrals<N>, Failure>
where
    F: FnMut(f64) -> Result<[f64; N]>,
{
    if b <= a {
        return Ok(([0.0; N], [0.0; N], [0.0; N]));
    }
    let first = apply_rule(&mut f, a, b).map_err(Failure::Integrand)?;
    let tol = rel_tol.max(ROUNDOFF_FLOOR);
    // Most calls converge on the first rule: answer before setting up the interval table,
    // whose initialisation (64 pieces) would otherwise dominate short integrals.
    if (0..N).all(|c| first.err[c] <= tol * first.abs[c].max(scales[c] * first.abs[0])) {
        return Ok((first.value, first.err, first.abs));
    }
    let mut pieces = [first; MAX_INTERVALS];
    let mut count = 1;
    loop {
        let mut value = [0.0; N];
        let mut abs = [0.0; N];
        let mut err = [0.0; N];
        for p in &pieces[..count] {
            for c in 0..N {
                value[c] += p.value[c];
                abs[c] += p.abs[c];
                err[c] += p.err[c];
            }
        }
        let raw_abs = abs;
        for c in 0..N {
            abs[c] = abs[c].max(scales[c] * abs[0]);
        }
        if (0..N).all(|c| err[c] <= tol * abs[c]) {
            return Ok((value, err, raw_abs));
        }
        // Bisect the piece with the largest error relative to its component's scale.
        let score = |p: &Piece<N>| {
            (0..N)
                .map(|c| if abs[c] > 0.0 { p.err[c] / abs[c] } else { 0.0 })
                .fold(0.0, f64::max)
        };
        let mut worst = 0;
        for k in 1..count {
            if score(&pieces[k]) > score(&pieces[worst]) {
                worst = k;
            }
        }
        let p = pieces[worst];
        let mid = 0.5 * (p.a + p.b);
        if count >= MAX_INTERVALS || mid <= p.a || mid >= p.b {
            return Err(Failure::Stalled);
        }
        pieces[worst] = apply_rule(&mut f, p.a, mid).map_err(Failure::Integrand)?;
        pieces[count] = apply_rule(&mut f, mid, p.b).map_err(Failure::Integrand)?;
        count += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronrod_rule_is_exact_to_degree_22_and_gauss_to_13() {
        let rule = kronrod_rule();
        for d in 0..=22 {
            let exact = if d % 2 == 0 {
                2.0 / (d as f64 + 1.0)
            } else {
                0.0
            };
            let k: f64 = rule.iter().map(|(x, w, _)| w * x.powi(d)).sum();
            assert!(
                (k - exact).abs() < 1e-14,
                "kronrod degree {d}: {k} vs {exact}"
            );
            if d <= 13 {
                let g: f64 = rule.iter().map(|(x, _, w)| w * x.powi(d)).sum();
                assert!(
                    (g - exact).abs() < 1e-14,
                    "gauss degree {d}: {g} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn adaptive_rule_handles_a_peak() {
        // ∫_{-1}^{1} 1/(1e-4 + x²) dx = 2 atan(100)/0.01.
        let exact = 2.0 * 100.0_f64.atan() / 0.01;
        let [v] = integrate(|x| Ok([1.0 / (1e-4 + x * x)]), -1.0, 1.0, 1e-12, [1.0]).unwrap();
        assert!((v - exact).abs() < 1e-10 * exact);
    }
}
