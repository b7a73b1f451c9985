use tdcr::scenarios::*;
fn main() {
    let sc = fig6();
    let n: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(50);
    let mut best = f64::INFINITY;
    for _ in 0..n {
        let t0 = std::time::Instant::now();
        let p = sc.run().unwrap();
        std::hint::black_box(&p);
        best = best.min(t0.elapsed().as_secs_f64());
    }
    println!("fig6 best of {n}: {:.3} ms", best * 1e3);
}
