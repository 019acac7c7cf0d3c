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

/// The whole `history.csv`: the header and one row per generation, each line ending in a
/// newline.
pub fn history_csv(stats: &[ga::GenerationStats]) -> String {
    let mut csv = history_header();
    csv.push('\n');
    for s in stats {
        csv.push_str(&history_row(s));
        csv.push('\n');
    }
    csv
}
