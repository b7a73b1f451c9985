use tdcr::plan::Alphas;
use tdcr::scenarios::*;
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let mut sc = fig5();
    if args.len() >= 3 {
        sc.obstacles =
            vec![tdcr::obstacles::Obstacle::sphere([args[0], args[1], args[2]], 0.05).unwrap()];
    }
    if args.len() >= 4 {
        sc.options.repulsion_speed = args[3];
    }
    if args.len() >= 5 {
        sc.options.influence = args[4];
    }
    for (name, a) in [
        ("auto", None),
        ("a0", Some(vec![0.0])),
        ("a3", Some(vec![3.0])),
        ("a5", Some(vec![5.0])),
    ] {
        let t0 = std::time::Instant::now();
        let plan = match &a {
            None => sc.run_with(Alphas::Auto),
            Some(v) => sc.run_with(Alphas::Fixed(v)),
        }
        .unwrap();
        println!(
            "{name}: err {:.3e} ori {:.3e} clear {:.4} collided {} time {:?} amax {:.2}",
            plan.max_tip_position_error(),
            plan.max_tip_orientation_error(),
            plan.min_clearance(),
            plan.collided,
            t0.elapsed(),
            plan.alphas.iter().cloned().fold(0.0, f64::max)
        );
    }
}
