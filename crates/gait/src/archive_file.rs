//! `archive.csv`, a quality-diversity run's map of gaits (`cpgwalk repertoire`), written and
//! read in one place: one row per elite, by cell: `cell`, every gene by name (the problem's
//! layout), `j1`, `violation`, `distance` (simulated again; `NaN` where it could not be),
//! then each descriptor by name. Floats print as shortest round-trip decimals, so a row
//! reads back to the same bits.
//!
//! The reader ([`parse`]) takes a one-leg repertoire's archive: the 12 CPG genes of
//! `GENE_NAMES`, what adaptation on the bench searches.

use std::format;
use std::io::{self, Write};
use std::string::{String, ToString};
use std::vec::Vec;

use crate::{Descriptor, GENE_NAMES, GaitProblem};

/// The archive's file name in a repertoire's folder.
pub const FILE_NAME: &str = "archive.csv";

/// The columns after the genes, before the descriptors.
const COST_COLUMNS: [&str; 3] = ["j1", "violation", "distance"];

/// One elite of an archive, as `archive.csv` holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct Elite {
    /// Its cell in the archive.
    pub cell: usize,
    /// Its 12 CPG genes, in `GENE_NAMES`' order.
    pub genes: Vec<f64>,
    /// Its cost in the simulation (J1).
    pub j1: f64,
    /// Its constraint violation.
    pub violation: f64,
    /// The distance it walked in the simulation (m; `NaN`: not simulated again).
    pub distance: f64,
    /// Its descriptors, in the header's order.
    pub measures: Vec<f64>,
}

/// Writes `archive`'s elites, by cell, as `archive.csv` to `w`: the genes of `problem`'s
/// layout, the costs (each elite's distance simulated again on `problem`, in one batched
/// call) and `descriptors`' values.
///
/// # Errors
/// What `w` returns.
pub fn write(
    w: &mut impl Write,
    archive: &ga::Archive,
    problem: &GaitProblem,
    descriptors: &[Descriptor],
) -> io::Result<()> {
    let mut elites: Vec<&ga::Elite> = archive.elites().iter().collect();
    elites.sort_by_key(|e| e.cell);
    let rows: Vec<Vec<f64>> = elites.iter().map(|e| e.genome.clone()).collect();
    let costs = problem.costs_of(&rows);
    let header: Vec<&str> = core::iter::once("cell")
        .chain(problem.layout().names())
        .chain(COST_COLUMNS)
        .chain(descriptors.iter().map(|d| d.name()))
        .collect();
    writeln!(w, "{}", header.join(","))?;
    for (elite, cost) in elites.iter().zip(&costs) {
        let e = &elite.evaluation;
        let distance = cost.map_or(f64::NAN, |c| c.distance);
        write!(w, "{}", elite.cell)?;
        let values = elite
            .genome
            .iter()
            .chain([&e.cost, &e.violation, &distance])
            .chain(e.measures.as_slice());
        for v in values {
            write!(w, ",{v}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// The descriptors and elites of a one-leg repertoire's `archive.csv` text.
///
/// # Errors
/// What is wrong and where: an empty file, a header that is not a one-leg repertoire's, a
/// descriptor that is not a gait's, a row of the wrong length, a value that is not a finite
/// number (but a `NaN` distance), more than `ga::MAX_ARCHIVE_CELLS` elites, or none.
pub fn parse(text: &str) -> Result<(Vec<Descriptor>, Vec<Elite>), String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("the file is empty: a repertoire run writes archive.csv with a header")?
        .split(',')
        .collect();
    let genes = GENE_NAMES.len();
    let fixed = 1 + genes + COST_COLUMNS.len();
    let expected: Vec<&str> = core::iter::once("cell")
        .chain(GENE_NAMES)
        .chain(COST_COLUMNS)
        .collect();
    if header.len() <= fixed || header[..fixed] != expected[..] {
        return Err(format!(
            "the header must be `{},<descriptors>` (a one-leg repertoire's), got `{}`",
            expected.join(","),
            header.join(",")
        ));
    }
    let descriptors = header[fixed..]
        .iter()
        .map(|name| {
            Descriptor::from_name(name).ok_or_else(|| format!("`{name}` is not a gait descriptor"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut elites = Vec::new();
    for (row, line) in lines.enumerate() {
        let at = || format!("row {} (line {})", row + 1, row + 2);
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(format!(
                "{} has {} values, the header {}",
                at(),
                cells.len(),
                header.len()
            ));
        }
        if elites.len() >= ga::MAX_ARCHIVE_CELLS {
            return Err(format!("more than {} elites", ga::MAX_ARCHIVE_CELLS));
        }
        let cell = cells[0]
            .parse::<usize>()
            .map_err(|e| format!("{}: cell {:?}: {e}", at(), cells[0]))?;
        let mut values = Vec::with_capacity(cells.len() - 1);
        for (name, v) in header[1..].iter().zip(&cells[1..]) {
            let x: f64 = v
                .parse()
                .map_err(|e| format!("{}: {name} {v:?}: {e}", at()))?;
            // The distance is NaN where the simulation could not score the elite again.
            if !x.is_finite() && *name != "distance" {
                return Err(format!("{}: {name} is {x}, not a finite number", at()));
            }
            values.push(x);
        }
        elites.push(Elite {
            cell,
            genes: values[..genes].to_vec(),
            j1: values[genes],
            violation: values[genes + 1],
            distance: values[genes + 2],
            measures: values[genes + 3..].to_vec(),
        });
    }
    if elites.is_empty() {
        return Err("the archive has no elite: run the repertoire longer".to_string());
    }
    Ok((descriptors, elites))
}
