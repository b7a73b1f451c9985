//! A fixed workload for profiling `Robot::statics` (the benchmark's robot: m segments of
//! ℓ = 0.1 m, R = 0.01 m, holes at 0, 2.1, 4.2 rad, 10 disks each, gravity (−9.81, 0, 0) m/s²,
//! tip force (0.02, −0.01, 0) N, tensions 0.3/0/0.1 N per segment):
//! `valgrind --tool=callgrind target/release/examples/profile_statics [m] [n]`
//! (also prints the wall time per solve, for A/B runs outside valgrind).
use tdcr::statics::StaticsOptions;
use tdcr::{Convention, Robot, Segment};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2_000);
    let segs = (0..m)
        .map(|_| Segment::new(0.1, 0.01, Some(vec![0.0, 2.1, 4.2]), None, None, None).unwrap())
        .collect();
    let r = Robot::new(segs, Convention::TorsionFree).unwrap();
    let tensions: Vec<f64> = (0..m).flat_map(|_| [0.3, 0.0, 0.1]).collect();
    let mut opts = StaticsOptions::for_robot(&r);
    opts.gravity = [-9.81, 0.0, 0.0];
    opts.tip_force = [0.02, -0.01, 0.0];
    let start = std::time::Instant::now();
    let mut acc = 0.0;
    let mut iterations = 0;
    for _ in 0..n {
        let res = r.statics(&tensions, &opts).unwrap();
        assert!(res.converged, "{}", res.reason);
        acc += res.q[0];
        iterations = res.iterations;
        if n == 1 {
            println!("λ_min = {}", res.min_stiffness_eigenvalue);
        }
    }
    let us = start.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!("statics m={m}: {us:.2} µs per solve, {iterations} iterations ({acc:.3})");
}
