//! Heap allocations in the planners' steady state, counted by a global allocator that this
//! test binary installs (its tests take turns: the counter is global).
//!
//! [`Planner::step_into`] refills the caller's output and the planner's own buffers (the
//! team's per-step vectors, the filters' update reports and snapshots, the partition's
//! cells and search buffers, the law's shares and commands, Lloyd's triangulation, which the
//! next step repairs). Each report keeps its own cell storage (the cells are copied into it,
//! not traded with the partition's buffers), and a storage that must grow takes twice the
//! count it must hold: once warm, a step of `GuaranteedCoverage` or of `Lloyd` allocates
//! nothing, at 8 to 1,000 robots. [`Planner::step`] allocates, beyond that, the output it
//! returns: its two vectors and each reported cell's vertices. With `parallel`, rayon's
//! workers take their own partition workspaces and collect into fresh vectors, so the bound
//! there is linear in the team's size.
//!
//! The steady state is the planner bench's: the paper's scenario scaled with the team
//! (region, density and landmark grid; every robot sees a few landmarks), warmed up in
//! closed loop, then one step's input repeated (the same observations, zero odometry). The
//! filters then sit near their fixed point and the cells drift by a few vertices over
//! hundreds of steps. Two kinds of growth are warm-up and end within [`WARM_UP`] steps: the
//! filters' innovation windows (100 measurements, 200 pairs) double their storage until
//! they stop growing (the last at step 60 or so here), and the first step with an empty gV
//! cell builds the team Voronoi's buffers. (With the region scaled alone, robots far from
//! the sixteen landmarks saw none, and their disks grew without end.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use coverage_control::geometry::Cell;
use coverage_control::planner::{Planner, StepInput, StepOutput};

#[path = "common/warmed.rs"]
mod warmed;
use warmed::{scaled_scenario, warmed};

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

/// Held by each test for its whole run: the counter is global, so tests must not overlap.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Allocations made by `f` (the tests take [`SERIAL`], so no other test counts meanwhile).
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

/// Steps before the counted ones: past the last doubling of the filters' innovation
/// windows (about step 60 in these scenarios).
const WARM_UP: usize = 70;

/// Steps `planner` for [`WARM_UP`] steps, then counts the allocations of further steps
/// beyond their output: the most in one of ten.
fn internal_allocations<P: Planner>(name: &str, mut planner: P, input: &StepInput) -> usize {
    for _ in 0..WARM_UP {
        planner.step(input).expect("step");
    }
    let counts: Vec<usize> = (0..10)
        .map(|_| {
            let (out, count) = allocations(|| planner.step(input).expect("step"));
            let known = output_allocations(&out);
            assert!(
                count >= known,
                "{name}: {count} allocations, fewer than {known}"
            );
            count - known
        })
        .collect();
    counts.into_iter().max().unwrap_or(0)
}

/// Steps `planner` into one reused output for [`WARM_UP`] steps, then counts the
/// allocations of `steps` further steps into it: their total, and the most in one step.
fn step_into_allocations<P: Planner>(
    mut planner: P,
    input: &StepInput,
    steps: usize,
) -> (usize, usize) {
    let mut out = StepOutput::default();
    for _ in 0..WARM_UP {
        planner.step_into(input, &mut out).expect("step");
    }
    (0..steps)
        .map(|_| allocations(|| planner.step_into(input, &mut out).expect("step")).1)
        .fold((0, 0), |(total, most), n| (total + n, most.max(n)))
}

/// Stepping into a reused output allocates nothing once warm (with `parallel`, the fork-join
/// collects into fresh vectors), over 130 steps (20 at 1,000 robots, for time). Before each
/// report kept its own cell storage, the cells' storage went round four buffers (the
/// partition's two, the planner's output and the caller's), and a storage too small grew to
/// 1.25 times the count: 200 robots then allocated 10 times in these 130 steps and 1,000
/// robots 13 times in these 20, as cells crept past the largest their storage had held.
#[test]
fn steady_step_into_allocates_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (robots, steps) in [(8, 130), (32, 130), (200, 130), (1000, 20)] {
        let s = scaled_scenario(robots);
        let (lloyd, input) = warmed(&s, s.lloyd_planner().expect("planner"));
        let (lloyd, lloyd_most) = step_into_allocations(lloyd, &input, steps);
        let (ours, input) = warmed(&s, s.guaranteed_planner().expect("planner"));
        let (ours, ours_most) = step_into_allocations(ours, &input, steps);
        eprintln!(
            "{robots} robots, {steps} steps into one output: {lloyd} allocations (Lloyd, at \
             most {lloyd_most} in a step), {ours} (GuaranteedCoverage, at most {ours_most})"
        );
        if !cfg!(feature = "parallel") {
            assert_eq!(lloyd, 0, "Lloyd, {robots} robots");
            assert_eq!(ours, 0, "GuaranteedCoverage, {robots} robots");
        }
    }
}

/// [`Planner::step`] allocates its output and, beyond it, what `step_into` does.
#[test]
fn step_allocates_its_output_and_little_else() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for robots in [8, 32] {
        let s = scaled_scenario(robots);
        let (lloyd, input) = warmed(&s, s.lloyd_planner().expect("planner"));
        let lloyd = internal_allocations("Lloyd", lloyd, &input);
        let (ours, input) = warmed(&s, s.guaranteed_planner().expect("planner"));
        let ours = internal_allocations("GuaranteedCoverage", ours, &input);
        eprintln!("{robots} robots: {lloyd} (Lloyd), {ours} (GuaranteedCoverage)");
        if cfg!(feature = "parallel") {
            // rayon's threads take their own partition workspaces and collect into fresh
            // vectors.
            assert!(lloyd <= 4 * robots + 20, "Lloyd, {robots} robots: {lloyd}");
            assert!(
                ours <= 4 * robots + 20,
                "GuaranteedCoverage, {robots} robots: {ours}"
            );
        } else {
            assert_eq!(lloyd, 0, "Lloyd, {robots} robots");
            assert_eq!(ours, 0, "GuaranteedCoverage, {robots} robots");
        }
    }
}
