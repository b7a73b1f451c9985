//! A fixed workload for instruction-count profiling of the core:
//! `valgrind --tool=callgrind target/release/examples/profile_core [forward|jacobian|dcm|batch|batch_forward|batch_loop] [m] [n]`
//! (`batch`, `batch_forward`: the SIMD batch kernels; `batch_loop`: single calls on rayon;
//! `batch* m n rounds`: 1 + rounds rounds of n rows, the first untimed, default 20;
//! with COLD=1 in the environment the cache is flushed between rounds)
//! (also prints the wall time per call, for A/B runs outside valgrind).
use tdcr::{Convention, Coordinates, JacobianKind, Point, Robot, Segment};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("jacobian");
    let m: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let segs = (0..m)
        .map(|_| Segment::new(0.2, 0.015, None, None, Some(0.02), None).unwrap())
        .collect();
    let r = Robot::new(segs, Convention::TorsionFree).unwrap();
    let q: Vec<f64> = (0..2 * m).map(|i| 0.5 + 0.1 * i as f64).collect();
    let mut out = vec![0.0; 16 * (m + 1) + 12 * m];
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    if what.starts_with("batch") {
        // n rows through the batch functions (rayon; RAYON_NUM_THREADS=1 for one core), 20 rounds
        // pseudo-random rows as in benchmarks/run.py: κ in [0, 5) 1/m, φ in [−π, π) (an LCG)
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let qs: Vec<f64> = (0..n * 2 * m)
            .map(|i| {
                let u = uniform();
                if i % 2 == 0 {
                    5.0 * u
                } else {
                    std::f64::consts::PI * (2.0 * u - 1.0)
                }
            })
            .collect();
        let mut jac = vec![0.0; 16 * (m + 1) * n];
        let (kp, tip, hybrid) = (Coordinates::KappaPhi, Point::Frame(m), JacobianKind::Hybrid);
        let rounds: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(20);
        // one untimed round first: faults in the output pages and starts rayon's pool
        // COLD=1: 64 MB written between rounds (untimed), so the output is not in cache, as
        // in the Python benchmark where the peers' temporaries run between the rounds
        let mut evict = std::env::var_os("COLD").map(|_| vec![0u8; 64 << 20]);
        let mut elapsed = std::time::Duration::ZERO;
        for round in 0..=rounds {
            if let Some(e) = evict.as_mut() {
                e.iter_mut().for_each(|b| *b = b.wrapping_add(round as u8));
                std::hint::black_box(&e);
            }
            let start = std::time::Instant::now();
            match what {
                "batch_loop" => tdcr::batch::for_each(&qs, 2 * m, &mut jac, 12 * m, |x, out| {
                    r.jacobian_into(x, kp, tip, hybrid, out)
                }),
                "batch_forward" => tdcr::batch::forward(&r, &qs, kp, &mut jac),
                _ => tdcr::batch::jacobian(&r, &qs, kp, tip, hybrid, &mut jac[..12 * m * n]),
            }
            .unwrap();
            if round > 0 {
                elapsed += start.elapsed();
            }
        }
        let ns = elapsed.as_nanos() as f64 / (rounds * n) as f64;
        println!("batch m={m}: {ns:.1} ns per row ({})", jac[3]);
        return;
    }
    let start = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..n {
        match what {
            "dcm" => tdcr::dcm::dcm_step(
                &r,
                &q,
                Coordinates::KappaPhi,
                &tdcr::dcm::DcmRequest::tip(&[0.01, 0.0, 0.0], tdcr::dcm::Task::Position),
                &mut out[..2 * m],
            )
            .unwrap(),
            "forward" => r
                .forward_into(&q, Coordinates::KappaPhi, &mut out[..16 * (m + 1)])
                .unwrap(),
            _ => r
                .jacobian_into(
                    &q,
                    Coordinates::KappaPhi,
                    Point::Frame(m),
                    JacobianKind::Hybrid,
                    &mut out[..12 * m],
                )
                .unwrap(),
        }
        acc += out[3];
    }
    let ns = start.elapsed().as_nanos() as f64 / n as f64;
    println!("{what} m={m}: {ns:.1} ns per call ({acc})");
}
