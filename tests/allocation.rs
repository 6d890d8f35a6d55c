//! Heap allocations in the planners' steady state, counted by a global allocator that this
//! test binary (its own process, one test) installs.
//!
//! Not zero, and why. A step returns a fresh [`StepOutput`] that owns its reports, so it
//! must allocate what the caller receives: the `commands` and `reports` vectors and, per
//! robot, the vertices of the reported cells (Lloyd's Voronoi cell, or the gV and dgV cells).
//! Each filter's update returns its
//! [`UpdateReport`](coverage_control::estimation::UpdateReport), one vector per robot that
//! observed something. Beyond those, measured on the paper's scenario: the team's per-step
//! vectors (`planner/team.rs`: about one per robot), the law's shares and the covariances
//! (one vector each) and `delaunator`'s triangulation for the team Voronoi (a dozen
//! vectors). A breakdown by call site showed
//! no allocation in the partition's cells, envelopes and search buffers, the moments or
//! the bound once warm.
//! The test pins those counts with an upper bound linear in the team's size, so that a
//! new allocation in the hot path fails it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use coverage_control::geometry::Cell;
use coverage_control::planner::{Planner, StepInput, StepOutput};
use coverage_control::sim::Scenario;

#[path = "common/warmed.rs"]
mod warmed;
use warmed::warmed;

/// Counts allocations (and reallocations) while `COUNTING` is set.
struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` (this test binary runs one test at a time: see `main` below).
fn allocations<T>(f: impl FnOnce() -> T) -> (T, usize) {
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    let out = f();
    COUNTING.store(false, Ordering::SeqCst);
    (out, ALLOCATIONS.load(Ordering::SeqCst))
}

/// What the caller receives from a step: two vectors and, per robot, each non-empty
/// reported cell's vertices.
fn output_allocations(out: &StepOutput) -> usize {
    let cell = |c: &Cell| usize::from(!c.vertices().is_empty());
    2 + out
        .reports
        .iter()
        .map(|r| cell(&r.cell) + r.outer_cell.as_ref().map_or(0, cell))
        .sum::<usize>()
}

/// The filters' update reports: one per robot whose input has observations.
fn filter_reports(input: &StepInput) -> usize {
    input
        .robots
        .iter()
        .filter(|r| !r.observations.is_empty())
        .count()
}

/// Steps `planner` a few times to fill its buffers, then counts the allocations of further
/// steps beyond their output and the filters' reports; all steady steps must agree.
fn internal_allocations<P: Planner>(name: &str, mut planner: P, input: &StepInput) -> usize {
    for _ in 0..3 {
        planner.step(input).expect("step");
    }
    let counts: Vec<usize> = (0..3)
        .map(|_| {
            let (out, count) = allocations(|| planner.step(input).expect("step"));
            let known = output_allocations(&out) + filter_reports(input);
            assert!(
                count >= known,
                "{name}: {count} allocations, fewer than {known}"
            );
            count - known
        })
        .collect();
    counts.into_iter().max().unwrap_or(0)
}

/// The paper's scenario with `robots` robots, the region's side grown as √robots so the
/// team is as dense as in the paper.
fn scenario(robots: usize) -> Scenario {
    let mut s = Scenario {
        steps: 5,
        ..Scenario::paper()
    };
    let side = 10.0 * (robots as f64 / s.robots.count as f64).sqrt();
    s.region.max = [side, side];
    s.robots.count = robots;
    s
}

/// The allocations beyond output and filter reports stay within a small linear bound.
#[test]
fn planners_allocate_little_beyond_their_output() {
    for robots in [8, 32] {
        let s = scenario(robots);
        let (lloyd, input) = warmed(&s, s.lloyd_planner().expect("planner"));
        let lloyd = internal_allocations("Lloyd", lloyd, &input);
        let (ours, input) = warmed(&s, s.guaranteed_planner().expect("planner"));
        let ours = internal_allocations("GuaranteedCoverage", ours, &input);
        eprintln!("{robots} robots: {lloyd} (Lloyd), {ours} (GuaranteedCoverage)");
        // Measured: 34–37 and 28 for 8 robots, 69–96 and 87 for 32.
        assert!(lloyd <= 3 * robots + 20, "Lloyd, {robots} robots: {lloyd}");
        // With `parallel`, rayon's threads take their own partition workspaces: 43 and 120.
        let per_robot = if cfg!(feature = "parallel") { 4 } else { 3 };
        assert!(
            ours <= per_robot * robots + 20,
            "GuaranteedCoverage, {robots} robots: {ours}"
        );
    }
}
