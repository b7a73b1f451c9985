use tdcr::obstacles::Obstacle;
use tdcr::plan::Alphas;
use tdcr::scenarios::*;
fn main() {
    let spec = std::env::args().nth(1).unwrap_or_default();
    let mut sc = fig6();
    if !spec.is_empty() {
        sc.obstacles = spec
            .split(';')
            .map(|o| {
                let v: Vec<&str> = o.split_whitespace().collect();
                let f: Vec<f64> = v[1..].iter().map(|x| x.parse().unwrap()).collect();
                match v[0] {
                    "s" => Obstacle::sphere([f[0], f[1], f[2]], f[3]).unwrap(),
                    "c" => Obstacle::capsule([f[0], f[1], f[2]], [f[3], f[4], f[5]], f[6]).unwrap(),
                    _ => Obstacle::oriented_box(
                        [f[0], f[1], f[2]],
                        [f[3], f[4], f[5]],
                        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                    )
                    .unwrap(),
                }
            })
            .collect();
    }
    for (name, a) in [
        ("auto", None),
        ("a0", Some(vec![0.0])),
        ("a3", Some(vec![3.0])),
    ] {
        let plan = match &a {
            None => sc.run_with(Alphas::Auto),
            Some(v) => sc.run_with(Alphas::Fixed(v)),
        }
        .unwrap();
        let n = plan.n_config;
        let mut per = vec![f64::INFINITY; sc.obstacles.len()];
        for i in 0..plan.n_steps {
            for (o, ob) in sc.obstacles.iter().enumerate() {
                let c = tdcr::obstacles::min_clearance(
                    &sc.robot,
                    &plan.q[i * n..(i + 1) * n],
                    tdcr::Coordinates::Curvature,
                    std::slice::from_ref(ob),
                )
                .unwrap()
                .unwrap()
                .1
                .clearance;
                per[o] = per[o].min(c);
            }
        }
        println!(
            "{name}: err {:.3e} ori {:.3e} clear {:.4} per {:?} collided {}",
            plan.max_tip_position_error(),
            plan.max_tip_orientation_error(),
            plan.min_clearance(),
            per.iter()
                .map(|x| (x * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>(),
            plan.collided
        );
    }
}
