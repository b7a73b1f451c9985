use tdcr::scenarios::*;
fn main() {
    for seed in std::env::args().skip(1).map(|a| a.parse::<u64>().unwrap()) {
        let sc = random_scene(seed);
        let p = sc.run().unwrap();
        let n = p.n_config;
        let (i, _) = p
            .clearance
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |a, (i, &c)| if c < a.1 { (i, c) } else { a },
            );
        let c = tdcr::obstacles::min_clearance(
            &sc.robot,
            &p.q[i * n..(i + 1) * n],
            tdcr::Coordinates::Curvature,
            &sc.obstacles,
        )
        .unwrap()
        .unwrap()
        .1;
        let c0 = tdcr::obstacles::min_clearance(
            &sc.robot,
            &sc.q0,
            tdcr::Coordinates::Curvature,
            &sc.obstacles,
        )
        .unwrap()
        .unwrap()
        .1;
        let al: Vec<f64> = p.alphas[i * p.n_points..(i + 1) * p.n_points].to_vec();
        println!(
            "{}: step {i} clear {:.3} seg {} sigma {:.3}; initial clear {:.3} seg {}; alphas {:?}",
            sc.name, c.clearance, c.segment, c.sigma, c0.clearance, c0.segment, al
        );
    }
}
