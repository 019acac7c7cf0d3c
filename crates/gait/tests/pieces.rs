//! Small pieces of the library: the history file's rows and the robust costs' aggregates.
//! (Integration tests rather than unit tests, so the test build does not compile the
//! library a second time.)

use gait::robust::Aggregate;
use gait::{Costs, HISTORY_COLUMNS, history_header, history_row};

#[test]
fn a_row_has_a_value_per_column() {
    let mut s = ga::GenerationStats {
        generation: 3,
        best_cost: -1.5,
        best_violation: 0.0,
        mean_cost: 2.0,
        worst_cost: 9.0,
        std_cost: 0.1,
        feasible_fraction: 0.5,
        invalid: 1,
        diversity: 0.25,
        evaluations: 200,
        wall_time_s: 1.25,
        front_size: None,
        hypervolume: None,
    };
    assert_eq!(history_row(&s), "3,-1.5,0,2,9,0.1,0.5,1,0.25,200,1.25,,");
    s.front_size = Some(7);
    s.hypervolume = Some(2.5e7);
    let row = history_row(&s);
    assert_eq!(row.split(',').count(), HISTORY_COLUMNS.len());
    assert!(row.ends_with(",7,25000000"), "{row}");
    assert_eq!(history_header().split(',').count(), HISTORY_COLUMNS.len());
}

fn costs(distance: f64) -> Costs {
    Costs {
        j1: -distance,
        j2: -distance,
        energy: 1.0,
        violation: 0.0,
        distance,
    }
}

#[test]
fn aggregates_take_the_worst_side() {
    let c = [costs(1.0), costs(0.2), costs(0.6)];
    assert_eq!(Aggregate::Worst.of(&c).distance, 0.2);
    assert_eq!(Aggregate::Worst.of(&c).j1, -0.2);
    assert!((Aggregate::Mean.of(&c).distance - 0.6).abs() < 1e-15);
    // Towards the worst: q50 is the median, q100 the worst.
    assert_eq!(Aggregate::Quantile(0.5).of(&c).distance, 0.6);
    assert_eq!(Aggregate::Quantile(1.0).of(&c).distance, 0.2);
    assert_eq!(Aggregate::Quantile(0.75).of(&c).distance, 0.4);
}

#[test]
fn names_round_trip() {
    for a in [Aggregate::Mean, Aggregate::Worst, Aggregate::Quantile(0.9)] {
        assert_eq!(a.to_string().parse::<Aggregate>(), Ok(a));
    }
    assert!("q0".parse::<Aggregate>().is_err());
    assert!("median".parse::<Aggregate>().is_err());
}
