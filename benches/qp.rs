//! The small dense QP of the whole-arm planner: the hand-written dual active-set solver
//! (`tdcr::qp::DenseQp`) against Clarabel (setup + solve, as each velocity evaluation needs a
//! new problem). `cargo bench --bench qp`.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;
use std::hint::black_box;
use tdcr::qp::DenseQp;

/// A problem of the planner's shape: H = JᵀJ + λI with a 3 × n tip Jacobian, `rows`
/// constraints of which about a quarter are active at the solution.
fn problem(n: usize, rows: usize) -> (DMatrix<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut s = 0x2545F4914F6CDD1Du64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let j = DMatrix::from_fn(3, n, |_, _| 0.05 * rnd());
    let h = j.transpose() * &j + DMatrix::identity(n, n) * 1e-6;
    let xd = [0.01, -0.02, 0.005];
    let g: Vec<f64> = (0..n)
        .map(|c| -(0..3).map(|r| j[(r, c)] * xd[r]).sum::<f64>())
        .collect();
    let c: Vec<f64> = (0..rows * n).map(|_| 0.05 * rnd()).collect();
    let b: Vec<f64> = (0..rows)
        .map(|i| if i % 4 == 0 { 1e-3 } else { -0.01 })
        .collect();
    (h, g, c, b)
}

fn clarabel_solve(h: &DMatrix<f64>, g: &[f64], c: &[f64], b: &[f64]) -> f64 {
    let (n, rows) = (g.len(), b.len());
    let (mut colptr, mut rowval, mut nzval) = (vec![0], vec![], vec![]);
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(h[(i, j)]);
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(n, n, colptr, rowval, nzval);
    let (mut colptr, mut rowval, mut nzval) = (vec![0], vec![], vec![]);
    for j in 0..n {
        for i in 0..rows {
            rowval.push(i);
            nzval.push(-c[i * n + j]);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(rows, n, colptr, rowval, nzval);
    let nb: Vec<f64> = b.iter().map(|v| -v).collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let mut s = DefaultSolver::new(&p, g, &a, &nb, &[NonnegativeConeT(rows)], settings).unwrap();
    s.solve();
    s.solution.x[0]
}

fn bench(cr: &mut Criterion) {
    for (n, rows) in [(12, 15), (16, 20)] {
        let (h, g, c, b) = problem(n, rows);
        let mut qp = DenseQp::new();
        let mut x = vec![0.0; n];
        qp.solve(&h, &g, &c, &b, &mut x);
        eprintln!(
            "n = {n}, rows = {rows}: {} active, {} iterations",
            qp.multipliers().iter().filter(|&&u| u > 0.0).count(),
            qp.iterations()
        );
        cr.bench_function(&format!("dense_active_set_n{n}_rows{rows}"), |bch| {
            bch.iter(|| black_box(qp.solve(black_box(&h), &g, &c, &b, &mut x)))
        });
        cr.bench_function(&format!("clarabel_n{n}_rows{rows}"), |bch| {
            bch.iter(|| black_box(clarabel_solve(black_box(&h), &g, &c, &b)))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
