//! Criterion benchmarks of the DCM step and the planner. `cargo bench --bench dcm`.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tdcr::dcm::{DcmRequest, DcmWorkspace, Method, Task};
use tdcr::obstacles::Obstacle;
use tdcr::plan::PlanMethod;
use tdcr::plan::{plan_dcm, Alphas, PlanOptions, TipPath};
use tdcr::scenarios::{fig6, line_path, paper_robot};
use tdcr::Coordinates;

/// The paper's method (eq 56) with the other defaults.
fn paper_options() -> PlanOptions {
    PlanOptions::with_method(PlanMethod::Paper)
}

fn bench(c: &mut Criterion) {
    let m = 6;
    let r = paper_robot(m);
    let q: Vec<f64> = (0..2 * m).map(|i| 0.8 + 0.1 * i as f64).collect();
    let mut ws = DcmWorkspace::new(&r);
    let mut out = vec![0.0; 2 * m];
    for (name, task, method) in [
        ("step_position_paper_m6", Task::Position, Method::Paper),
        ("step_pose_paper_m6", Task::Pose, Method::Paper),
        (
            "step_pose_task_priority_m6",
            Task::Pose,
            Method::TaskPriority,
        ),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let request = DcmRequest {
                    tip_velocity: &[0.01, 0.0, -0.01, 0.0, 0.0, 0.0][..task.rows()],
                    task,
                    points: &[5],
                    point_velocities: &[[0.0, 0.05, 0.0]],
                    alphas: &[2.0],
                    damping: 1e-4,
                    point_damping: 0.0,
                    method,
                };
                ws.step(
                    &r,
                    black_box(&q),
                    Coordinates::Curvature,
                    &request,
                    &mut out,
                )
                .unwrap()
            })
        });
    }
    let sc = fig6();
    c.bench_function("plan_fig6_1001_steps_3_obstacles_m6", |b| {
        b.iter(|| black_box(sc.run().unwrap()))
    });
    // 1000 steps, 3 spheres, m = 6, position task
    let q0 = sc.q0.clone();
    let p0 = sc.tip0();
    let path = line_path(p0, nalgebra::Vector3::new(0.0, 0.0, -0.1));
    let obs = [
        Obstacle::sphere([0.3, 0.2, 0.8], 0.04).unwrap(),
        Obstacle::sphere([0.1, -0.2, 0.5], 0.04).unwrap(),
        Obstacle::sphere([-0.2, 0.0, 0.6], 0.05).unwrap(),
    ];
    c.bench_function("plan_line_1001_steps_3_spheres_m6", |b| {
        b.iter(|| {
            black_box(
                plan_dcm(
                    &r,
                    &q0,
                    TipPath::Positions(&path),
                    0.01,
                    &obs,
                    &[3, 5],
                    Alphas::Auto,
                    &paper_options(),
                )
                .unwrap(),
            )
        })
    });
}

/// The README's 4-segment scene (tests/unit/test_plan_verdict.py): a sphere beside Σ2 and a
/// capsule beside Σ3, 501 samples at dt = 0.01 s, paper method with points [2, 3].
fn bench_issue12(c: &mut Criterion) {
    use tdcr::model::{Convention, Segment};
    use tdcr::plan::PlanMethod;
    let segs = (0..4)
        .map(|_| Segment::new(0.1, 0.008, None, None, Some(0.012), Some(30.0)).unwrap())
        .collect();
    let r = tdcr::Robot::new(segs, Convention::TorsionFree).unwrap();
    let q0 = [3.0, 0.0, 3.0, 0.0, 2.0, 0.0, 2.0, 0.0];
    let tip = r.frames(&q0, Coordinates::Curvature).unwrap()[4].p;
    let path = line_path(tip, nalgebra::Vector3::new(0.0, 0.05, 0.0));
    let t = path.len() / 3;
    let path: Vec<f64> = (0..501)
        .flat_map(|i| {
            let j = i * (t - 1) / 500;
            [path[3 * j], path[3 * j + 1], path[3 * j + 2]]
        })
        .collect();
    // the obstacles of the test, placed beside the tip-only plan's final Σ2 and Σ3
    let free = plan_dcm(
        &r,
        &q0,
        TipPath::Positions(&path),
        0.01,
        &[],
        &[],
        Alphas::Auto,
        &paper_options(),
    )
    .unwrap();
    let fr = r
        .frames(&free.q[500 * 8..], Coordinates::Curvature)
        .unwrap();
    let (p2, x2) = (fr[2].p, fr[2].r.column(0).into_owned());
    let (p3, x3) = (fr[3].p, fr[3].r.column(0).into_owned());
    let c2 = p2 - x2 * 0.016;
    let c3 = p3 + x3 * 0.014;
    let e3 = c3 + x3 * 0.03;
    let obs = [
        Obstacle::sphere([c2[0], c2[1], c2[2]], 0.006).unwrap(),
        Obstacle::capsule([c3[0], c3[1], c3[2]], [e3[0], e3[1], e3[2]], 0.004).unwrap(),
    ];
    for method in [PlanMethod::Paper, PlanMethod::TaskPriority] {
        let opt = PlanOptions::with_method(method);
        c.bench_function(
            &format!("plan_issue12_501_samples_{}", method.name()),
            |b| {
                b.iter(|| {
                    black_box(
                        plan_dcm(
                            &r,
                            &q0,
                            TipPath::Positions(&path),
                            0.01,
                            &obs,
                            &[2, 3],
                            Alphas::Auto,
                            &opt,
                        )
                        .unwrap(),
                    )
                })
            },
        );
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench, bench_issue12
}
criterion_main!(benches);
