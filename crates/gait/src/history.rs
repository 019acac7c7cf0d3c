//! `history.csv`, a run's statistics one generation a row: the columns are the fields of
//! [`ga::GenerationStats`], in [`HISTORY_COLUMNS`]' order. The CLI writes the file; Python's
//! `Result.history` and `Optimizer.history()` have the same columns
//! (`cpgwalk.HISTORY_COLUMNS`).

use std::string::{String, ToString};

/// The columns of `history.csv` (and the keys of Python's history). The last two are
/// NSGA-II's (its front's size and hypervolume), empty for the other optimisers.
pub const HISTORY_COLUMNS: [&str; 13] = [
    "generation",
    "best_cost",
    "best_violation",
    "mean_cost",
    "worst_cost",
    "std_cost",
    "feasible_fraction",
    "invalid",
    "diversity",
    "evaluations",
    "wall_time_s",
    "front_size",
    "hypervolume",
];

/// The header line of `history.csv`, without the newline.
pub fn history_header() -> String {
    HISTORY_COLUMNS.join(",")
}

/// One generation as a `history.csv` row, without the newline: the values in
/// [`HISTORY_COLUMNS`]' order, floats as shortest round-trip decimals, NSGA-II's
/// `front_size` and `hypervolume` empty where the generation has none.
pub fn history_row(s: &ga::GenerationStats) -> String {
    let front = s.front_size.map_or_else(String::new, |n| n.to_string());
    let hv = s.hypervolume.map_or_else(String::new, |v| v.to_string());
    std::format!(
        "{},{},{},{},{},{},{},{},{},{},{},{front},{hv}",
        s.generation,
        s.best_cost,
        s.best_violation,
        s.mean_cost,
        s.worst_cost,
        s.std_cost,
        s.feasible_fraction,
        s.invalid,
        s.diversity,
        s.evaluations,
        s.wall_time_s
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
