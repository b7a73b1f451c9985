//! Criterion benchmarks of the DCM step and the planner. `cargo bench --bench dcm`.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tdcr::dcm::{DcmRequest, DcmWorkspace, Method, Task};
use tdcr::obstacles::Obstacle;
use tdcr::plan::{plan_dcm, Alphas, PlanOptions, TipPath};
use tdcr::scenarios::{fig6, line_path, paper_robot};
use tdcr::Coordinates;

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
                    &PlanOptions::default(),
                )
                .unwrap(),
            )
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
