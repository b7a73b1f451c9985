//! Runs the Fig 6 scene (m = 6, 3 obstacles, 1001 samples) with `method = "paper"` and
//! `method = "qp"` in turn and prints the median on-CPU time of each, the substeps of a plan
//! and a checksum of its q (bits); with a second argument `qp` or `paper`, only that method (for a profiler):
//! `cargo run --release --example profile_qp -- 50`.
use tdcr::plan::PlanMethod;
use tdcr::scenarios::fig6;

/// Time this thread has run on a CPU (ns), from Linux's schedstat: on a loaded machine the
/// wall time also counts the time other processes held the cores.
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let only = std::env::args().nth(2);
    let mut sc = fig6();
    // the figure's characteristic point is the paper method's; "qp" takes none
    let paper_points = std::mem::take(&mut sc.points);
    let paper_options = sc.options.method;
    let mut times = [Vec::new(), Vec::new()];
    let mut substeps = [0; 2];
    let mut checksum = [0u64; 2];
    for _ in 0..n {
        for (k, method) in [PlanMethod::Paper, PlanMethod::Qp].into_iter().enumerate() {
            if only.as_ref().is_some_and(|o| o != method.name()) {
                continue;
            }
            sc.options.method = match method {
                PlanMethod::Paper => paper_options,
                _ => method.into(),
            };
            sc.points = match method {
                PlanMethod::Qp => vec![],
                _ => paper_points.clone(),
            };
            let c0 = cpu_ns();
            let plan = sc.run().unwrap();
            times[k].push((cpu_ns() - c0) as f64 * 1e-9);
            assert!(plan.success, "{method:?}: {}", plan.reason);
            substeps[k] = plan.substeps.iter().sum();
            // a fingerprint of the planned q, bit for bit: equal across two builds when a
            // change was meant to leave the plans as they were
            checksum[k] = plan
                .q
                .iter()
                .fold(0u64, |a, x| a.rotate_left(5) ^ x.to_bits());
            std::hint::black_box(plan);
        }
    }
    for (k, name) in ["paper", "qp"].iter().enumerate() {
        let t = &mut times[k];
        if t.is_empty() {
            continue;
        }
        t.sort_by(f64::total_cmp);
        println!(
            "{name}: median {:.2} ms on-CPU over {n}, {} substeps, q checksum {:016x}",
            1e3 * t[t.len() / 2],
            substeps[k],
            checksum[k]
        );
    }
}
