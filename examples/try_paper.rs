use coverage_control::sim::Scenario;
fn main() -> Result<(), coverage_control::Error> {
    let s = Scenario::paper();
    let t = std::time::Instant::now();
    let a = s.run_guaranteed()?;
    let ta = t.elapsed();
    let b = s.run_lloyd()?;
    println!("ours {:?} lloyd {:?}", ta, t.elapsed() - ta);
    for k in (0..s.steps).step_by(25) {
        println!("{k:4} ours {:8.3} r {:.3} bound {:.3} | lloyd {:8.3}", a.steps[k].true_cost, a.steps[k].mean_radius(), a.steps[k].mean_bound(), b.steps[k].true_cost);
    }
    println!("final ours {:.4} lloyd {:.4} settle {:?} {:?} hit {:.4}", a.final_cost(), b.final_cost(), a.settling_step(0.01), b.settling_step(0.01), a.disk_hit_rate());
    Ok(())
}
