//! The paper's Figs 4–6 and the robustness scenes (geometry in `tdcr::scenarios`).
//! `cargo test --release --test figures -- --nocapture` prints the metrics table.
use std::time::Instant;
use tdcr::plan::{Alphas, Plan};
use tdcr::scenarios::{fig4, fig5, fig6, random_scene, Scenario};

fn timed(sc: &Scenario, alphas: Option<&[f64]>) -> (Plan, f64) {
    // best of 3 for the timing
    let mut best = f64::INFINITY;
    let mut plan = None;
    for _ in 0..3 {
        let t0 = Instant::now();
        let p = match alphas {
            None => sc.run().unwrap(),
            Some(a) => sc.run_with(Alphas::Fixed(a)).unwrap(),
        };
        best = best.min(t0.elapsed().as_secs_f64());
        plan = Some(p);
    }
    (plan.unwrap(), best)
}

fn row(name: &str, p: &Plan, secs: f64) {
    println!(
        "| {name:<22} | {:>10.3e} | {:>10} | {:>9.2} | {:>8} | {:>6} | {:>8.2} | {:>7} |",
        p.max_tip_position_error(),
        if p.max_tip_orientation_error().is_nan() {
            "free".to_string()
        } else {
            format!("{:.2e}", p.max_tip_orientation_error().to_degrees())
        },
        p.min_clearance() * 1000.0,
        p.collided,
        p.clip_count,
        secs * 1000.0,
        p.success
    );
}

#[test]
fn figures_4_to_6() {
    println!("| scene                  | max tip err (m) | max ori err (deg) | min clearance (mm) | collided | clips | time (ms) | success |");
    let f4 = fig4();
    let (p, t) = timed(&f4, None);
    row("fig4", &p, t);
    assert!(p.max_tip_position_error() < 1e-4);
    assert!(!p.collided && p.success, "{}", p.reason);

    let f5 = fig5();
    let (p, t) = timed(&f5, None);
    row("fig5 (alpha auto)", &p, t);
    assert!(p.max_tip_position_error() < 1e-4);
    assert!(p.max_tip_orientation_error().to_degrees() < 0.1);
    assert!(p.min_clearance() > 0.0 && !p.collided && p.success);
    let (p, t) = timed(&f5, Some(&[3.0]));
    row("fig5 (alpha = 3)", &p, t);
    assert!(p.min_clearance() > 0.0);
    let (p, t) = timed(&f5, Some(&[0.0]));
    row("fig5 (alpha = 0)", &p, t);
    assert!(p.collided && !p.success, "the baseline must collide");
    assert!(p.reason.starts_with("collision with"), "{}", p.reason);

    let f6 = fig6();
    let (p, t) = timed(&f6, None);
    row("fig6 (alpha auto)", &p, t);
    assert!(p.max_tip_position_error() < 1e-4);
    assert!(p.max_tip_orientation_error().to_degrees() < 0.1);
    assert!(p.min_clearance() > 0.0 && !p.collided && p.success);
    let (p, t) = timed(&f6, Some(&[0.0]));
    row("fig6 (alpha = 0)", &p, t);
    assert!(p.collided && !p.success, "the baseline must collide");
    assert!(p.reason.starts_with("collision with"), "{}", p.reason);
}

#[test]
fn robustness_random_lines_and_circles() {
    let n: u64 = 100;
    let mut ok = 0;
    let mut fails = vec![];
    for seed in 0..n {
        let sc = random_scene(seed);
        let good = match sc.run() {
            Ok(p) => {
                // judged by the worst sample, not the last
                let e = p.max_tip_position_error();
                let g = e < 1e-3 && p.min_clearance() > 0.0 && p.clip_count == 0;
                assert_eq!(p.success, g, "{}: {}", sc.name, p.reason);
                if !g {
                    fails.push(format!("{}: {}", sc.name, p.reason));
                }
                g
            }
            Err(e) => {
                fails.push(format!("{}: {e}", sc.name));
                false
            }
        };
        ok += good as u64;
    }
    println!(
        "robustness: {ok}/{n} scenes with max tip error < 1 mm, positive clearance and no limit reached"
    );
    for f in &fails {
        println!("  {f}");
    }
    assert!(ok * 100 >= 95 * n, "{ok}/{n}");
}
