//! The animate example's files: one SVG frame per snapshot of a run, and the same frames as
//! an animated GIF, drawn by `coverage_control::plot`.

use std::path::{Path, PathBuf};

use coverage_control::plot::{self, AnimationOptions, Frame, GifAnimation};
use coverage_control::sim::Scenario;
use indicatif::ProgressBar;

use super::AnyResult;
use super::runs::MethodRun;

/// The frames of `run`: its snapshots, with their cells, and its last step.
pub fn frames(run: &MethodRun) -> Vec<Frame<'_>> {
    let snapshots = &run.snapshots;
    // A snapshot step past the run's end cannot happen; such a step would simply be skipped.
    let mut out: Vec<Frame<'_>> = snapshots
        .iter()
        .filter_map(|s| {
            let rec = run.history.steps.get(s.step)?;
            Some(Frame {
                step: s.step,
                time: s.step as f64 * run.history.dt,
                true_poses: &rec.true_poses,
                disks: &rec.disks,
                reports: &s.reports,
            })
        })
        .collect();
    // End on the last step (with the final cells) if the snapshots missed it.
    if let Some(&last) = plot::frames(&run.history, 0).last()
        && out.last().is_none_or(|f| f.step != last.step)
    {
        out.push(last);
    }
    out
}

/// Writes `dir/frame_NNNN.svg` for every frame of `run` and, when `gif` is set,
/// `dir/animation.gif` with the same frames, sized and timed by `options` (whose title is
/// replaced by the method's name); `progress` counts the frames written (twice as many with
/// the GIF). Returns the files written, frames first.
pub fn write_animation(
    dir: &Path,
    scenario: &Scenario,
    run: &MethodRun,
    gif: bool,
    options: &AnimationOptions,
    progress: &ProgressBar,
) -> AnyResult<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let region = scenario.region()?;
    let landmarks = scenario.landmark_positions()?;
    let frames = frames(run);
    let options = AnimationOptions {
        title: run.method.label().to_owned(),
        ..options.clone()
    };
    progress.set_length((frames.len() * if gif { 2 } else { 1 }) as u64);
    let mut written = Vec::with_capacity(frames.len() + 1);
    for f in &frames {
        let path = dir.join(format!("frame_{:04}.svg", f.step));
        plot::frame_svg(&path, &region, &landmarks, f, &options)?;
        progress.inc(1);
        written.push(path);
    }
    if gif && !frames.is_empty() {
        let path = dir.join("animation.gif");
        let mut animation = GifAnimation::new(&path, &region, &landmarks, &options)?;
        for f in &frames {
            animation.push(f)?;
            progress.inc(1);
        }
        animation.finish()?;
        written.push(path);
    }
    Ok(written)
}
