//! `pareto.csv`: an NSGA-II run's front of feasible non-dominated gaits in (J1, energy), one
//! row each, sorted by J1: `j1,energy,distance,violation` and the run's genes by name (its
//! `gait::GeneLayout`: the paper's 12, then any feedback and two-leg genes). Floats print as
//! shortest round-trip decimals, so the genes read back to the bit.

use std::io::Write;
use std::path::Path;

use anyhow::{Result, bail};
use gait::GeneLayout;

use crate::output;

/// The columns before the genes.
const COST_COLUMNS: [&str; 4] = ["j1", "energy", "distance", "violation"];

/// One gait of a front, as `pareto.csv` holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    /// `J1 = -sum x_b`.
    pub j1: f64,
    /// The energy sum `sum (theta2^2 + theta3^2)`.
    pub energy: f64,
    /// The distance walked, in metres.
    pub distance: f64,
    /// The constraint violation (0 on a feasible front).
    pub violation: f64,
    /// The genes, in the front's layout.
    pub genes: Vec<f64>,
}

/// A `pareto.csv` read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// The genes' layout, from the header.
    pub layout: GeneLayout,
    /// The gaits, in the file's order.
    pub members: Vec<Member>,
}

/// The header line of a front of `layout`'s genes.
fn header(layout: &GeneLayout) -> String {
    COST_COLUMNS
        .iter()
        .copied()
        .chain(layout.names())
        .collect::<Vec<_>>()
        .join(",")
}

/// The (J1, energy) points of a front's members with two objectives.
pub fn points(front: &[ga::Individual]) -> Vec<[f64; 2]> {
    front
        .iter()
        .filter_map(|i| match *i.evaluation.objective_values() {
            [a, b] => Some([a, b]),
            _ => None,
        })
        .collect()
}

/// Writes `front` (already sorted by J1, as NSGA-II keeps it) to `path` atomically; each
/// member's distance is simulated again, in one batched call.
pub fn write(path: &Path, front: &[ga::Individual], problem: &gait::GaitProblem) -> Result<()> {
    let rows: Vec<Vec<f64>> = front.iter().map(|i| i.genome.clone()).collect();
    let costs = problem.costs_of(&rows);
    output::write_atomic(path, |w| {
        writeln!(w, "{}", header(problem.layout()))?;
        for (member, c) in front.iter().zip(&costs) {
            let objectives = member.evaluation.objective_values();
            let (j1, energy) = match *objectives {
                [a, b] => (a, b),
                _ => (member.evaluation.cost, f64::NAN),
            };
            let distance = c.as_ref().map_or(f64::NAN, |c| c.distance);
            write!(
                w,
                "{j1},{energy},{distance},{}",
                member.evaluation.violation
            )?;
            for g in &member.genome {
                write!(w, ",{g}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

/// Parses a `pareto.csv`: the header's cost columns, then the names of a gene layout.
///
/// # Errors
/// A wrong header, a row of the wrong length, or a field that is not a number or not finite
/// (but a NaN distance, which was not simulated), naming the line and the column.
pub fn parse(text: &str) -> Result<Front> {
    let mut lines = text.lines();
    let costs = COST_COLUMNS.join(",");
    let layout = match lines.next() {
        Some(h) => {
            let fields: Vec<&str> = h.trim_end().split(',').collect();
            let (head, genes) = fields.split_at(COST_COLUMNS.len().min(fields.len()));
            if head != COST_COLUMNS {
                bail!("line 1: the header is {h:?}, expected {costs:?} and the genes' names");
            }
            GeneLayout::from_names(genes).ok_or_else(|| {
                anyhow::anyhow!(
                    "line 1: the header's genes {:?} are not the genes of a run (the 12 of a \
                     kind of CPG, e.g. {:?}, then feedback and two-leg genes in their order)",
                    genes.join(","),
                    gait::GENE_NAMES.join(",")
                )
            })?
        }
        None => bail!("the file is empty (expected the header {costs:?} and the genes' names)"),
    };
    let names: Vec<&str> = COST_COLUMNS.iter().copied().chain(layout.names()).collect();
    let width = names.len();
    let mut members = Vec::new();
    for (i, line) in lines.enumerate() {
        let number = i + 2;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.trim_end().split(',').collect();
        if fields.len() != width {
            bail!("line {number}: {} fields, expected {width}", fields.len());
        }
        let mut values = Vec::with_capacity(width);
        for (field, name) in fields.iter().zip(&names) {
            match field.parse::<f64>() {
                // The distance is NaN where it was not simulated; every other value is finite
                // in a front that evolve wrote.
                Ok(v) if v.is_finite() || (*name == "distance" && v.is_nan()) => values.push(v),
                Ok(_) => bail!("line {number}: {name} = {field:?} is not a finite number"),
                Err(_) => bail!("line {number}: {name} = {field:?} is not a number"),
            }
        }
        members.push(Member {
            j1: values[0],
            energy: values[1],
            distance: values[2],
            violation: values[3],
            genes: values[4..].to_vec(),
        });
    }
    Ok(Front { layout, members })
}
