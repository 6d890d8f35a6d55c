//! Contact counting against a brute-force count of every pair, and in the simulator's record.

use coverage_control::sim::count_contacts;
use nalgebra::Point2;
use proptest::prelude::*;

/// Every pair compared: the definition, O(n²).
fn brute_force(positions: &[Point2<f64>], radii: &[f64]) -> usize {
    let mut n = 0;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let d = (positions[i] - positions[j]).norm();
            if d < radii[i] + radii[j] || d == 0.0 {
                n += 1;
            }
        }
    }
    n
}

/// Up to 600 robots in a 10 m square (crowded enough for many contacts at radius 0.3), some
/// of them copies of others (exact coincidences), radii up to `max_radius`. Most draws are
/// larger than the 200 robots up to which the count compares every pair, so the tree is
/// what is tested.
fn configuration(max_radius: f64) -> impl Strategy<Value = (Vec<Point2<f64>>, Vec<f64>)> {
    (
        prop::collection::vec((0.0..10.0f64, 0.0..10.0f64, 0.0..=max_radius), 0..600),
        prop::collection::vec(any::<prop::sample::Index>(), 0..10),
    )
        .prop_map(|(robots, copies)| {
            let mut p: Vec<Point2<f64>> =
                robots.iter().map(|&(x, y, _)| Point2::new(x, y)).collect();
            let mut r: Vec<f64> = robots.iter().map(|&(_, _, r)| r).collect();
            if !p.is_empty() {
                for c in copies {
                    let k = c.index(p.len());
                    p.push(p[k]);
                    r.push(r[k]);
                }
            }
            (p, r)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn the_tree_counts_what_every_pair_counts((p, r) in configuration(0.3)) {
        prop_assert_eq!(count_contacts(&p, &r).unwrap(), brute_force(&p, &r));
    }

    #[test]
    fn point_robots_touch_only_where_they_coincide((p, _) in configuration(0.0)) {
        let zero = vec![0.0; p.len()];
        prop_assert_eq!(count_contacts(&p, &zero).unwrap(), brute_force(&p, &zero));
    }

    /// Mixed sizes: one large body among small ones, which the query's reach must cover.
    #[test]
    fn one_large_body_among_small_ones((p, mut r) in configuration(0.05), big in 0.5..2.0f64) {
        if let Some(first) = r.first_mut() {
            *first = big;
        }
        prop_assert_eq!(count_contacts(&p, &r).unwrap(), brute_force(&p, &r));
    }
}

#[test]
fn contact_is_strictly_closer_than_the_sum_of_radii() {
    let p = [Point2::new(0.0, 0.0), Point2::new(0.5, 0.0)];
    assert_eq!(count_contacts(&p, &[0.25, 0.25]).unwrap(), 0);
    assert_eq!(count_contacts(&p, &[0.25, 0.2500001]).unwrap(), 1);
}

#[test]
fn bad_radii_are_errors_naming_the_robot() {
    let p = [Point2::new(0.0, 0.0), Point2::new(1.0, 0.0)];
    assert!(count_contacts(&p, &[0.1]).is_err());
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        let e = count_contacts(&p, &[0.1, bad]).unwrap_err().to_string();
        assert!(e.contains("robot 1 body radius"), "{e}");
    }
}
