//! A seeded random-input driver over every layer's entry points, on stable Rust: adversarial
//! f64 patterns (NaN payloads, ±∞, ±MAX, subnormals, 1e±300, one-ulp neighbours, huge
//! offsets), checking that nothing panics, that every `Ok` is finite and inside the region
//! where it should be, and that the cells keep their invariants.
//!
//! `cargo run --release --example fuzz -- --seconds 30 [--seed N]` runs the targets in turn
//! until the time is up, prints executions per second per target, and exits with an error on
//! the first panic or broken invariant, printing the seed and iteration that reproduce it
//! (`--seed S --start I --iterations 1`). CI runs it for a bounded time; `fuzz/` has the same
//! targets for cargo-fuzz on nightly.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use coverage_control::control::{MomentumDescent, MomentumGains, TrackerLimits, UnicycleTracker};
use coverage_control::coverage::{Gaussian, centroid_error_bound_from_masses, moments};
use coverage_control::estimation::{EkfSlam, Observation, RangeBearing, SlamOptions, Unicycle};
use coverage_control::geometry::{
    ConvexPolygon, Disk, dual_guaranteed_cells, guaranteed_cells, voronoi_cells,
};
use coverage_control::planner::{Planner, RobotInput, StepInput};
use coverage_control::sim::Scenario;
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, RngExt, SeedableRng};

/// Drives the crate's entry points with adversarial input.
#[derive(Parser)]
struct Args {
    /// Seconds to run (split over the targets).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Base seed; iteration `i` of a target uses seed `seed + i`.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// First iteration (to reproduce one).
    #[arg(long, default_value_t = 0)]
    start: u64,
    /// Stop a target after this many iterations (default: run until the time is up).
    #[arg(long)]
    iterations: Option<u64>,
    /// Only the targets whose name contains this.
    #[arg(long)]
    only: Option<String>,
}

/// A broken invariant, with what was seen.
type Outcome = Result<(), String>;

/// An adversarial value around `typical`: ordinary values most of the time, then the edge
/// patterns.
fn value<R: Rng + ?Sized>(rng: &mut R, typical: f64) -> f64 {
    match rng.random_range(0..24) {
        0 => f64::NAN,
        1 => f64::from_bits(0x7ff8_dead_beef_0001), // a NaN with a payload
        2 => f64::INFINITY,
        3 => f64::NEG_INFINITY,
        4 => f64::MAX,
        5 => -f64::MAX,
        6 => f64::MIN_POSITIVE * 0.5, // subnormal
        7 => -5e-324,
        8 => 1e300,
        9 => -1e-300,
        10 => 0.0,
        11 => -0.0,
        12 => f64::from_bits(typical.to_bits().wrapping_add(1)), // one ulp up
        13 => typical * 1e7 + 5e5,                               // UTM-like offset
        14 => typical * 1e-12,
        _ => typical * rng.random_range(-2.0..2.0),
    }
}

fn point<R: Rng + ?Sized>(rng: &mut R, scale: f64) -> Point2<f64> {
    Point2::new(value(rng, scale), value(rng, scale))
}

fn finite(what: &str, v: f64) -> Outcome {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{what} = {v}"))
    }
}

/// A random region: usually a valid rectangle or hull, sometimes garbage.
fn region<R: Rng + ?Sized>(rng: &mut R) -> Option<ConvexPolygon> {
    let r = match rng.random_range(0..3) {
        0 => {
            let a = point(rng, 5.0);
            let b = Point2::new(a.x + value(rng, 10.0).abs(), a.y + value(rng, 10.0).abs());
            ConvexPolygon::rectangle(a, b)
        }
        1 => {
            let n = rng.random_range(0..8);
            let pts: Vec<_> = (0..n).map(|_| point(rng, 10.0)).collect();
            ConvexPolygon::from_convex_hull(&pts)
        }
        _ => ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)),
    };
    r.ok()
}

fn polygon_target(rng: &mut StdRng) -> Outcome {
    let Some(reg) = region(rng) else {
        return Ok(());
    };
    finite("area", reg.area())?;
    if reg.area().is_nan() || reg.area() <= 0.0 {
        return Err(format!("a valid region of area {}", reg.area()));
    }
    let c = reg.centroid();
    if !reg.contains(&c) {
        return Err(format!("centroid {c} outside its region"));
    }
    let q = point(rng, 20.0);
    if let Ok(p) = reg.project(&q) {
        finite("projection x", p.x)?;
        finite("projection y", p.y)?;
        // Inside, to rounding at the region's scale.
        let (lo, hi) = reg.bounding_box();
        let slack = 1e-9 * (hi - lo).norm();
        if p.x < lo.x - slack || p.x > hi.x + slack || p.y < lo.y - slack || p.y > hi.y + slack {
            return Err(format!("projection {p} of {q} outside the region's box"));
        }
    }
    let dir = Vector2::new(value(rng, 1.0), value(rng, 1.0));
    if let Ok(t) = reg.ray_exit_distance(&c, &dir) {
        finite("ray exit distance", t)?;
    }
    Ok(())
}

fn partition_target(rng: &mut StdRng) -> Outcome {
    let Some(reg) = region(rng) else {
        return Ok(());
    };
    let (lo, hi) = reg.bounding_box();
    let n = rng.random_range(1..9);
    let mut disks = Vec::new();
    for _ in 0..n {
        let c = if rng.random_bool(0.8) {
            Point2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y))
        } else {
            point(rng, (hi - lo).norm())
        };
        let r = if rng.random_bool(0.7) {
            0.02 * (hi - lo).norm() * rng.random::<f64>()
        } else {
            value(rng, 0.1)
        };
        match Disk::new(c, r) {
            Ok(d) => disks.push(d),
            Err(_) => return Ok(()),
        }
    }
    let tol = if rng.random_bool(0.8) {
        1e-3 * (hi - lo).norm()
    } else {
        value(rng, 1e-3)
    };
    let sites: Vec<_> = disks.iter().map(Disk::center).collect();
    if let Ok(cells) = voronoi_cells(&reg, &sites) {
        let total: f64 = cells.iter().map(|c| c.area()).sum();
        finite("V area", total)?;
        // To the region's own rounding: its coordinates carry ε × magnitude each.
        let magnitude = lo.x.abs().max(lo.y.abs()).max(hi.x.abs()).max(hi.y.abs());
        let slack = 1e-6 * reg.area() + 100.0 * f64::EPSILON * magnitude * (hi - lo).norm();
        if (total - reg.area()).abs() > slack {
            return Err(format!("V areas sum to {total}, region {}", reg.area()));
        }
    }
    let gv = guaranteed_cells(&reg, &disks, tol);
    let dgv = dual_guaranteed_cells(&reg, &disks, tol);
    if let (Ok(gv), Ok(dgv)) = (gv, dgv) {
        for (g, d) in gv.iter().zip(&dgv) {
            finite("gV area", g.area())?;
            finite("dgV area", d.area())?;
            if g.area() < 0.0 || g.area() > d.area() * (1.0 + 1e-9) + 1e-12 * reg.area() {
                return Err(format!("gV area {} vs dgV area {}", g.area(), d.area()));
            }
        }
    }
    Ok(())
}

fn coverage_target(rng: &mut StdRng) -> Outcome {
    let Some(reg) = region(rng) else {
        return Ok(());
    };
    let Ok(density) = Gaussian::isotropic(point(rng, 5.0), value(rng, 3.0)) else {
        return Ok(());
    };
    if let Ok(m) = moments(&reg, &density) {
        finite("mass", m.mass())?;
        finite("first moment x", m.first_moment().x)?;
        if let Some(c) = m.centroid() {
            finite("centroid x", c.x)?;
        }
    }
    if let Ok(b) =
        centroid_error_bound_from_masses(value(rng, 1.0), value(rng, 2.0), value(rng, 3.0))
    {
        finite("bound", b)?;
        if b < 0.0 {
            return Err(format!("negative bound {b}"));
        }
    }
    Ok(())
}

fn estimation_target(rng: &mut StdRng) -> Outcome {
    let q = Matrix2::from_diagonal(&Vector2::new(
        value(rng, 1e-3).abs(),
        value(rng, 1e-3).abs(),
    ));
    let r = Matrix2::from_diagonal(&Vector2::new(
        value(rng, 1e-2).abs(),
        value(rng, 1e-3).abs(),
    ));
    let (Ok(motion), Ok(sensor)) = (
        Unicycle::new(q),
        RangeBearing::new(r, value(rng, 10.0).abs(), 6.0),
    ) else {
        return Ok(());
    };
    let p0 = Matrix3::from_diagonal_element(value(rng, 1e-3).abs());
    let pose = Vector3::new(value(rng, 1.0), value(rng, 1.0), value(rng, 1.0));
    let options = if rng.random_bool(0.5) {
        SlamOptions::default()
    } else {
        SlamOptions::nearest_neighbour()
    };
    let Ok(mut slam) = EkfSlam::new(pose, p0, motion, sensor, options) else {
        return Ok(());
    };
    for _ in 0..6 {
        let _ = slam.predict(
            &Vector2::new(value(rng, 0.5), value(rng, 0.3)),
            value(rng, 0.1),
        );
        let obs: Vec<_> = (0..rng.random_range(0..4))
            .map(|_| Observation::new(value(rng, 3.0), value(rng, 1.0), rng.random_range(0..5)))
            .collect();
        let _ = slam.update(&obs);
        let _ = slam.update_at(value(rng, 10.0), &obs);
        let x = slam.state();
        let p = slam.covariance();
        if !x.iter().chain(p.iter()).all(|v| v.is_finite()) {
            return Err("a filter holds a non-finite state or covariance".into());
        }
        if let Some(i) = (0..p.nrows()).find(|&i| p[(i, i)] < 0.0) {
            return Err(format!("variance {i} of the state is {}", p[(i, i)]));
        }
        if let Ok(radius) = slam.uncertainty_radius(0.99) {
            finite("radius", radius)?;
        }
    }
    Ok(())
}

fn control_target(rng: &mut StdRng) -> Outcome {
    let gains = MomentumGains {
        step_size: value(rng, 0.5),
        momentum: value(rng, 0.5),
        max_step: value(rng, 0.1),
        nesterov: rng.random_bool(0.5),
    };
    if let Ok(mut d) = MomentumDescent::new(gains) {
        for _ in 0..4 {
            if let Ok(w) = d.step_within(
                &Vector2::new(value(rng, 1.0), value(rng, 1.0)),
                value(rng, 0.1),
            ) {
                finite("momentum step x", w.x)?;
                finite("momentum step y", w.y)?;
            }
        }
    }
    let limits = TrackerLimits {
        max_speed: value(rng, 1.0),
        max_turn_rate: value(rng, 2.0),
        ..TrackerLimits::default()
    };
    if let Ok(t) = UnicycleTracker::new(limits) {
        let pose = Vector3::new(value(rng, 1.0), value(rng, 1.0), value(rng, 1.0));
        if let Ok((v, w)) = t.command(&pose, &Vector2::new(value(rng, 1.0), value(rng, 1.0))) {
            finite("v", v)?;
            finite("omega", w)?;
        }
    }
    Ok(())
}

fn planner_target(rng: &mut StdRng) -> Outcome {
    let mut s = Scenario::paper();
    s.robots.count = rng.random_range(1..6);
    let Ok(mut planner) = s.guaranteed_planner() else {
        return Err("the paper scenario's planner failed".into());
    };
    for _ in 0..3 {
        let mut robots = Vec::new();
        for id in planner.robot_ids() {
            if rng.random_bool(0.1) {
                continue;
            }
            let odometry = Vector2::new(value(rng, 0.3), value(rng, 0.3));
            let observations = (0..rng.random_range(0..3))
                .map(|_| {
                    Observation::new(value(rng, 2.0), value(rng, 1.0), rng.random_range(0..20))
                })
                .collect();
            robots.push(RobotInput {
                id,
                odometry,
                observations,
            });
        }
        let dt = if rng.random_bool(0.9) {
            0.1
        } else {
            value(rng, 0.1)
        };
        if let Ok(out) = planner.step(&StepInput { dt, robots }) {
            let region = s.region().map_err(|e| e.to_string())?;
            for (c, r) in out.commands.iter().zip(&out.reports) {
                finite("command v", c.linear)?;
                finite("command omega", c.angular)?;
                finite("bound", r.centroid_error_bound)?;
                if !region.contains(&r.disk.center()) {
                    return Err(format!(
                        "disk centre {} outside the region",
                        r.disk.center()
                    ));
                }
            }
        }
    }
    Ok(())
}

fn scenario_target(rng: &mut StdRng) -> Outcome {
    let mut base = Scenario::paper();
    // Half the time a team with robot groups, every group field given, mutated as well.
    if rng.random_range(0..2) == 0 {
        base.robots.body_radius = 0.1;
        base.groups = vec![coverage_control::sim::GroupSpec {
            count: 3,
            noise: Some(coverage_control::sim::GroupNoiseSpec {
                speed: Some(0.25),
                turn_rate: Some(0.25),
                range: Some(0.1),
                bearing: Some(0.05),
            }),
            sensor: Some(coverage_control::sim::GroupSensorSpec::Own {
                max_range: Some(1.5),
                field_of_view_deg: Some(120.0),
            }),
            max_speed: Some(0.3),
            max_turn_rate: Some(1.0),
            body_radius: Some(0.2),
        }];
    }
    let mut text = base
        .to_toml_string()
        .map_err(|e| e.to_string())?
        .into_bytes();
    for _ in 0..rng.random_range(1..6) {
        if text.is_empty() {
            break;
        }
        let at = rng.random_range(0..text.len());
        match rng.random_range(0..4) {
            0 => text[at] = rng.random(),
            1 => {
                text.remove(at);
            }
            2 => text.insert(at, b"0123456789e-+.,[]\"= \n"[rng.random_range(0..21)]),
            _ => {
                let digits = format!("{}", value(rng, 1e9) as i64);
                for (k, b) in digits.bytes().enumerate() {
                    text.insert((at + k).min(text.len()), b);
                }
            }
        }
    }
    let text = String::from_utf8_lossy(&text);
    if let Ok(s) = Scenario::from_toml_str(&text) {
        s.validate()
            .map_err(|e| format!("parsed but invalid: {e}"))?;
    }
    Ok(())
}

type Target = (&'static str, fn(&mut StdRng) -> Outcome);

const TARGETS: [Target; 7] = [
    ("polygon", polygon_target),
    ("partition", partition_target),
    ("coverage", coverage_target),
    ("estimation", estimation_target),
    ("control", control_target),
    ("planner", planner_target),
    ("scenario", scenario_target),
];

/// One input from a fuzzer's bytes: the first byte picks the target, the next eight seed its
/// random numbers. Panics on a broken invariant (a fuzzer then keeps the input); panics
/// inside the crate propagate as they are.
pub fn run_bytes(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let mut seed = [0u8; 8];
    for (s, b) in seed.iter_mut().zip(rest) {
        *s = *b;
    }
    let (name, target) = TARGETS[usize::from(pick) % TARGETS.len()];
    let mut rng = StdRng::seed_from_u64(u64::from_le_bytes(seed));
    if let Err(broken) = target(&mut rng) {
        panic!("{name}: broken invariant: {broken}");
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    // Panics are caught and reported as failures; the default hook would only add noise.
    std::panic::set_hook(Box::new(|_| {}));
    let chosen: Vec<&Target> = TARGETS
        .iter()
        .filter(|(name, _)| args.only.as_ref().is_none_or(|o| name.contains(o.as_str())))
        .collect();
    let budget = Duration::from_secs_f64(args.seconds.max(0.0) / chosen.len().max(1) as f64);
    let mut failed = false;
    let mut total = 0u64;
    // One tick per target; the per-target lines print above the bar.
    let style =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} targets, now {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar());
    let progress = ProgressBar::new(chosen.len() as u64).with_style(style);
    for (name, target) in chosen {
        progress.set_message(*name);
        let started = Instant::now();
        let mut i = args.start;
        while started.elapsed() < budget && args.iterations.is_none_or(|n| i < args.start + n) {
            let seed = args.seed.wrapping_add(i);
            let mut rng = StdRng::seed_from_u64(seed);
            let outcome = catch_unwind(AssertUnwindSafe(|| target(&mut rng)));
            let message = match outcome {
                Ok(Ok(())) => None,
                Ok(Err(broken)) => Some(format!("broken invariant: {broken}")),
                Err(panic) => Some(format!(
                    "panic: {}",
                    panic
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                        .unwrap_or_default()
                )),
            };
            if let Some(m) = message {
                progress.suspend(|| println!(
                    "{name}: {m}\n  reproduce: cargo run --release --example fuzz -- --only {name} --seed {} --start {i} --iterations 1",
                    args.seed
                ));
                failed = true;
                break;
            }
            i += 1;
        }
        let runs = i - args.start;
        total += runs;
        let secs = started.elapsed().as_secs_f64();
        progress.suspend(|| {
            println!(
                "{name:>10}: {runs:>9} executions in {secs:.1} s ({:.0}/s)",
                runs as f64 / secs.max(1e-9)
            )
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    println!("{total} executions");
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
