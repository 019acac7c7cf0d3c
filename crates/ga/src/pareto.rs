//! Pareto tools for multi-objective search (all objectives minimised):
//! dominance and Deb's constrained dominance, fast non-dominated sorting,
//! crowding distance, the exact 2-objective hypervolume and the inverted
//! generational distance.

use core::cmp::Ordering;

use crate::{Evaluation, Individual};

/// Whether objective vector `a` Pareto-dominates `b` (minimisation): no worse
/// in every objective and better in at least one. Vectors of different
/// lengths, or with a NaN, never dominate.
#[must_use]
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut better = false;
    for (x, y) in a.iter().zip(b) {
        if x.is_nan() || y.is_nan() || x > y {
            return false;
        }
        better |= x < y;
    }
    better
}

/// Deb's constrained dominance (Deb et al. 2002, NSGA-II): a valid evaluation
/// dominates an invalid one; a feasible one dominates an infeasible one; of
/// two infeasible ones, the smaller violation dominates; of two feasible ones,
/// Pareto dominance of the [objectives](Evaluation::objective_values) decides.
/// Invalid evaluations (NaN or infinite parts) dominate nothing.
#[must_use]
pub fn constrained_dominates(a: &Evaluation, b: &Evaluation) -> bool {
    match (a.is_valid(), b.is_valid()) {
        (false, _) => return false,
        (true, false) => return true,
        (true, true) => {}
    }
    let (va, vb) = (a.violation_or_zero(), b.violation_or_zero());
    match (va == 0.0, vb == 0.0) {
        (true, true) => dominates(a.objective_values(), b.objective_values()),
        (true, false) => true,
        (false, true) => false,
        (false, false) => va < vb,
    }
}

/// Fast non-dominated sorting (Deb et al. 2002) under
/// [`constrained_dominates`]: the fronts, best first, each listing indices
/// into `evaluations` in increasing order. Every index is in exactly one
/// front; invalid evaluations end up together in the last one. `O(M N²)`.
#[must_use]
pub fn non_dominated_sort(evaluations: &[Evaluation]) -> Vec<Vec<usize>> {
    let n = evaluations.len();
    let mut dominated_by_count = vec![0usize; n];
    let mut dominates_list: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in (i + 1)..n {
            if constrained_dominates(&evaluations[i], &evaluations[j]) {
                dominates_list[i].push(j);
                dominated_by_count[j] += 1;
            } else if constrained_dominates(&evaluations[j], &evaluations[i]) {
                dominates_list[j].push(i);
                dominated_by_count[i] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by_count[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominates_list[i] {
                dominated_by_count[j] -= 1;
                if dominated_by_count[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        fronts.push(current);
        current = next;
    }
    fronts
}

/// The crowding distance (Deb et al. 2002) of each member of `front` (indices
/// into `evaluations`), in the order of `front`: for each objective, the
/// members sorted by it (ties by position in `front`) give the two extremes an
/// infinite distance and each other member the normalised gap between its
/// neighbours, summed over objectives. Invalid members get `0` and are left
/// out of the sorts.
#[must_use]
pub fn crowding_distance(evaluations: &[Evaluation], front: &[usize]) -> Vec<f64> {
    let mut distance = vec![0.0; front.len()];
    let valid: Vec<usize> = (0..front.len())
        .filter(|&k| evaluations[front[k]].is_valid())
        .collect();
    let Some(&first) = valid.first() else {
        return distance;
    };
    let m = evaluations[front[first]].objective_values().len();
    let value = |k: usize, o: usize| {
        evaluations[front[k]]
            .objective_values()
            .get(o)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let mut order = valid.clone();
    for o in 0..m {
        order.sort_by(|&a, &b| value(a, o).total_cmp(&value(b, o)).then(a.cmp(&b)));
        let (lo, hi) = (value(order[0], o), value(order[order.len() - 1], o));
        distance[order[0]] = f64::INFINITY;
        distance[order[order.len() - 1]] = f64::INFINITY;
        let span = hi - lo;
        if !span.is_finite() || span <= 0.0 {
            continue;
        }
        for w in order.windows(3) {
            distance[w[1]] += (value(w[2], o) - value(w[0], o)) / span;
        }
    }
    distance
}

/// The exact hypervolume of a set of 2-objective points (minimised) against
/// `reference`: the area dominated by the points and bounded by the reference
/// point, by a sweep over the points sorted by the first objective. Points
/// that do not strictly dominate `reference` in both objectives, or are not
/// finite, add nothing; dominated points and duplicates are allowed. `0` for
/// no points.
#[must_use]
pub fn hypervolume_2d(points: &[[f64; 2]], reference: [f64; 2]) -> f64 {
    let mut inside: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|p| {
            p[0].is_finite() && p[1].is_finite() && p[0] < reference[0] && p[1] < reference[1]
        })
        .collect();
    inside.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut area = 0.0;
    let mut ceiling = reference[1];
    for p in inside {
        if p[1] < ceiling {
            area += (reference[0] - p[0]) * (ceiling - p[1]);
            ceiling = p[1];
        }
    }
    area
}

/// The inverted generational distance: the mean, over the points of
/// `reference` (a dense sampling of the true front), of the Euclidean
/// distance to the nearest point of `obtained`. Infinite when `obtained` is
/// empty, `0` when `reference` is.
#[must_use]
pub fn igd<A: AsRef<[f64]>, B: AsRef<[f64]>>(obtained: &[A], reference: &[B]) -> f64 {
    if reference.is_empty() {
        return 0.0;
    }
    if obtained.is_empty() {
        return f64::INFINITY;
    }
    let total: f64 = reference
        .iter()
        .map(|r| {
            obtained
                .iter()
                .map(|o| {
                    let d2: f64 = r
                        .as_ref()
                        .iter()
                        .zip(o.as_ref())
                        .map(|(x, y)| (x - y) * (x - y))
                        .sum();
                    d2.sqrt()
                })
                .min_by(f64::total_cmp)
                .unwrap_or(f64::INFINITY)
        })
        .sum();
    total / reference.len() as f64
}

/// The non-dominated subset of `points` (minimisation), duplicates kept once,
/// in their original order.
#[must_use]
pub fn non_dominated<A: AsRef<[f64]> + Clone>(points: &[A]) -> Vec<A> {
    let mut out: Vec<A> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let p = p.as_ref();
        let beaten = points.iter().enumerate().any(|(j, q)| {
            let q = q.as_ref();
            dominates(q, p) || (j < i && q == p)
        });
        if !beaten {
            out.push(points[i].clone());
        }
    }
    out
}

/// The member of `front` with the lowest weighted sum `Σ weights[i] ·
/// objective[i]` (the first one on a tie), skipping invalid members and those
/// with another number of objectives than `weights`: the gait the weighted
/// cost `J2 = J1 + w_E · energy` picks from a (J1, energy) front is
/// `lowest_weighted_sum(front, &[1.0, w_e])`. `None` if no member qualifies.
#[must_use]
pub fn lowest_weighted_sum<'a>(front: &'a [Individual], weights: &[f64]) -> Option<&'a Individual> {
    let score = |i: &Individual| -> Option<f64> {
        let f = i.evaluation.objective_values();
        (i.evaluation.is_valid() && f.len() == weights.len())
            .then(|| f.iter().zip(weights).map(|(v, w)| v * w).sum::<f64>())
            .filter(|s| !s.is_nan())
    };
    let mut best: Option<(&Individual, f64)> = None;
    for member in front {
        if let Some(s) = score(member)
            && best.is_none_or(|(_, b)| s < b)
        {
            best = Some((member, s));
        }
    }
    best.map(|(member, _)| member)
}

/// Total order of objective vectors: lexicographic by `total_cmp`.
pub(crate) fn lexicographic(a: &[f64], b: &[f64]) -> Ordering {
    for (x, y) in a.iter().zip(b) {
        match x.total_cmp(y) {
            Ordering::Equal => {}
            other => return other,
        }
    }
    a.len().cmp(&b.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominance() {
        assert!(dominates(&[1.0, 2.0], &[1.0, 3.0]));
        assert!(!dominates(&[1.0, 3.0], &[1.0, 3.0]));
        assert!(!dominates(&[0.0, 4.0], &[1.0, 3.0]));
        assert!(!dominates(&[f64::NAN, 0.0], &[1.0, 3.0]));
        let f = |a, b, v| Evaluation::multi([a, b], v);
        assert!(constrained_dominates(&f(9.0, 9.0, 0.0), &f(0.0, 0.0, 0.1)));
        assert!(constrained_dominates(&f(9.0, 9.0, 0.1), &f(0.0, 0.0, 0.2)));
        assert!(!constrained_dominates(&f(1.0, 9.0, 0.0), &f(9.0, 1.0, 0.0)));
        assert!(constrained_dominates(
            &f(9.0, 9.0, 5.0),
            &Evaluation::INVALID
        ));
        assert!(!constrained_dominates(
            &f(f64::NAN, 0.0, 0.0),
            &f(9.0, 9.0, 5.0)
        ));
    }

    #[test]
    fn sorting_and_crowding() {
        let e: Vec<Evaluation> = [[1.0, 4.0], [2.0, 2.0], [4.0, 1.0], [3.0, 3.0], [5.0, 5.0]]
            .into_iter()
            .map(|p| Evaluation::multi(p, 0.0))
            .chain([Evaluation::INVALID, Evaluation::multi([0.0, 0.0], 1.0)])
            .collect();
        let fronts = non_dominated_sort(&e);
        assert_eq!(
            fronts,
            vec![vec![0, 1, 2], vec![3], vec![4], vec![6], vec![5]]
        );
        let d = crowding_distance(&e, &fronts[0]);
        assert_eq!(d[0], f64::INFINITY);
        assert_eq!(d[2], f64::INFINITY);
        assert!((d[1] - (3.0 / 3.0 + 3.0 / 3.0)).abs() < 1e-15);
        assert_eq!(crowding_distance(&e, &[5]), vec![0.0]);
    }

    #[test]
    fn hypervolume_sweep() {
        let hv = hypervolume_2d(
            &[[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [2.5, 2.5]],
            [4.0, 4.0],
        );
        assert!((hv - (3.0 + 2.0 + 1.0)).abs() < 1e-15, "{hv}");
        assert_eq!(hypervolume_2d(&[], [1.0, 1.0]), 0.0);
        assert_eq!(
            hypervolume_2d(&[[1.0, 1.0], [f64::NAN, 0.0]], [1.0, 2.0]),
            0.0
        );
    }

    #[test]
    fn weighted_pick() {
        let member = |a: f64, b: f64| Individual {
            genome: vec![a],
            evaluation: Evaluation::multi([a, b], 0.0),
        };
        let front = [
            member(-3000.0, 2000.0),
            member(-2000.0, 500.0),
            member(0.0, 0.0),
        ];
        let pick = |w: f64| lowest_weighted_sum(&front, &[1.0, w]).map(|i| i.genome[0]);
        assert_eq!(pick(0.0), Some(-3000.0));
        assert_eq!(pick(1.0), Some(-2000.0));
        assert_eq!(pick(10.0), Some(0.0));
        assert_eq!(lowest_weighted_sum(&front, &[1.0]), None);
        assert_eq!(lowest_weighted_sum(&[], &[1.0, 1.0]), None);
    }

    #[test]
    fn igd_and_filter() {
        let truth = [[0.0, 1.0], [1.0, 0.0]];
        assert_eq!(igd(&truth, &truth), 0.0);
        assert!((igd(&[[0.0, 1.0]], &truth) - 0.5 * 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(igd::<[f64; 2], _>(&[], &truth), f64::INFINITY);
        let nd = non_dominated(&[[1.0, 1.0], [0.0, 2.0], [1.0, 1.0], [2.0, 2.0]]);
        assert_eq!(nd, vec![[1.0, 1.0], [0.0, 2.0]]);
    }
}
