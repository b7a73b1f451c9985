use tdcr::scenarios::*;
fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let v: f64 = a[0].parse().unwrap();
    let inf: f64 = a[1].parse().unwrap();
    let tp = a[2] == "tp";
    let amax: f64 = a[3].parse().unwrap();
    let mut ok = 0;
    let mut fails = vec![];
    for seed in 0..100 {
        let mut sc = random_scene(seed);
        sc.options.repulsion_speed = v;
        sc.options.influence = inf;
        sc.options.alpha_max = amax;
        if tp {
            sc.options.method = tdcr::dcm::Method::TaskPriority;
        }
        match sc.run() {
            Ok(p) => {
                let e = p.tip_position_error[p.n_steps - 1];
                if e < 1e-3 && !p.collided {
                    ok += 1
                } else {
                    fails.push(format!("{} {:.1e} {:.3}", seed, e, p.min_clearance()))
                }
            }
            Err(e) => fails.push(format!("{seed} err {e}")),
        }
    }
    println!("{v} {inf} {tp} {amax}: {ok}/100 {:?}", fails);
}
