use tdcr::plan::Alphas;
use tdcr::scenarios::*;
use tdcr::Coordinates;
fn main() {
    for sc in [fig4(), fig5(), fig6()] {
        let t0 = std::time::Instant::now();
        let plan = if sc.points.is_empty() {
            sc.run().unwrap()
        } else {
            sc.run_with(Alphas::Fixed(&vec![0.0; sc.points.len()]))
                .unwrap()
        };
        let el = t0.elapsed();
        println!(
            "{} alpha0: err {:.3e} ori {:.3e} clear {:.4} time {:?}",
            sc.name,
            plan.max_tip_position_error(),
            plan.max_tip_orientation_error(),
            plan.min_clearance(),
            el
        );
        let n = plan.n_config;
        for i in (0..plan.n_steps).step_by(200) {
            let f = sc
                .robot
                .frames(&plan.q[i * n..(i + 1) * n], Coordinates::Curvature)
                .unwrap();
            let s: Vec<String> = f
                .iter()
                .map(|p| format!("({:.3},{:.3},{:.3})", p.p[0], p.p[1], p.p[2]))
                .collect();
            println!("  t={:.1} {}", plan.t[i], s.join(" "));
        }
    }
}
