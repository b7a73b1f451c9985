//! Shortcutting of a path of certified edges (each new one within a budget of
//! [`SHORTCUT_MIDPOINTS`] bisection midpoints): first greedily (from each waypoint, the
//! farthest later one reachable by a certified edge), then by random shortcuts between
//! points on two edges (Geraerts & Overmars 2007). Every edge kept is certified: a new edge
//! is certified before it replaces anything, and the pieces left of an old edge are parts of
//! a certified edge (they keep its proven clearance bound).

use super::certify::{lerp, Certifier, Path, SHORTCUT_MIDPOINTS};
use super::sampler::{Sampler, SHORTCUT_STREAM};
use super::state::Checker;
use std::time::Instant;

/// Random shortcut attempts after the greedy pass, and how many unsuccessful ones in a row
/// end them earlier (the path is then about as short as random shortcuts make it).
pub(crate) const RANDOM_SHORTCUTS: usize = 60;
pub(crate) const SHORTCUT_PATIENCE: usize = 12;

/// The path shortened in place; stops at the deadline.
pub(crate) fn shortcut(
    checker: &mut Checker,
    cert: &mut Certifier,
    path: &mut Path,
    seed: u64,
    deadline: Instant,
) {
    let budget = std::mem::replace(&mut cert.budget, SHORTCUT_MIDPOINTS);
    greedy(checker, cert, path, deadline);
    let mut sampler = Sampler::new(seed, SHORTCUT_STREAM, &checker.limits);
    let mut misses = 0;
    for _ in 0..RANDOM_SHORTCUTS {
        if path.q.len() < 3 || misses >= SHORTCUT_PATIENCE || Instant::now() >= deadline {
            break;
        }
        if random_shortcut(checker, cert, path, &mut sampler) {
            misses = 0;
        } else {
            misses += 1;
        }
    }
    cert.budget = budget;
}

/// From each waypoint, the farthest later waypoint a certified edge reaches.
fn greedy(checker: &mut Checker, cert: &mut Certifier, path: &mut Path, deadline: Instant) {
    let p = &path.q;
    let mut out = Path {
        q: vec![p[0].clone()],
        bounds: Vec::new(),
    };
    let mut i = 0;
    while i + 1 < p.len() {
        let (mut next, mut bound) = (i + 1, path.bounds[i]);
        for j in (i + 2..p.len()).rev() {
            if Instant::now() >= deadline {
                break;
            }
            if let Some(b) = cert.certify_ends_bound(checker, &p[i], &p[j]) {
                (next, bound) = (j, b);
                break;
            }
        }
        out.q.push(p[next].clone());
        out.bounds.push(bound);
        i = next;
    }
    *path = out;
}

/// One random shortcut: points a on edge i and b on edge j > i, joined if certified;
/// whether the path was shortened.
fn random_shortcut(
    checker: &mut Checker,
    cert: &mut Certifier,
    path: &mut Path,
    sampler: &mut Sampler,
) -> bool {
    let Path { q: path, bounds } = path;
    let edges = path.len() - 1;
    let (mut i, mut j) = (sampler.index(edges), sampler.index(edges));
    if i == j {
        return false;
    }
    if i > j {
        std::mem::swap(&mut i, &mut j);
    }
    let n = path[0].len();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    lerp(&path[i], &path[i + 1], sampler.uniform(), &mut a);
    lerp(&path[j], &path[j + 1], sampler.uniform(), &mut b);
    let old: f64 = (i..=j).map(|k| cert.distance(&path[k], &path[k + 1])).sum();
    let new = cert.distance(&path[i], &a) + cert.distance(&a, &b) + cert.distance(&b, &path[j + 1]);
    if new >= old - 1e-9 {
        return false;
    }
    let Some(bound) = cert.certify_ends_bound(checker, &a, &b) else {
        return false;
    };
    let tail = path.split_off(j + 1);
    path.truncate(i + 1);
    path.push(a);
    path.push(b);
    path.extend(tail);
    // path[i] → a is part of edge i, b → path[j + 1] part of edge j
    let tail = bounds.split_off(j + 1);
    let (bi, bj) = (bounds[i], bounds[j]);
    bounds.truncate(i);
    bounds.extend([bi, bound, bj]);
    bounds.extend(tail);
    true
}
