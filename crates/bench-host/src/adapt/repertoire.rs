//! A `cpgwalk repertoire` run's folder as adaptation reads it: `archive.csv` (one row per
//! elite: `cell`, the 12 CPG genes by name, `j1`, `violation`, `distance`, then each
//! descriptor by name) and `best.json` (the gait whose settings every elite shares).

use std::path::Path;

use gait::Descriptor;
use gait::file::GaitFile;

use super::AdaptError;

/// The largest `archive.csv` read (bytes): a million elites of 18 numbers.
const MAX_ARCHIVE_BYTES: u64 = 1 << 30;
/// The largest `best.json` read (bytes).
const MAX_GAIT_BYTES: u64 = 1 << 20;

/// One elite of the archive.
#[derive(Debug, Clone, PartialEq)]
pub struct Elite {
    /// Its cell in the archive.
    pub cell: usize,
    /// Its 12 CPG genes, in `gait::GENE_NAMES`' order.
    pub genes: Vec<f64>,
    /// Its cost in the simulation (J1).
    pub j1: f64,
    /// Its constraint violation.
    pub violation: f64,
    /// The distance it walked in the simulation (m).
    pub distance: f64,
    /// Its descriptors, in [`Repertoire::descriptors`]' order.
    pub measures: Vec<f64>,
}

/// A repertoire: its elites, the descriptors that map them, and the gait they share.
#[derive(Debug, Clone)]
pub struct Repertoire {
    /// The descriptors, in the archive's column order.
    pub descriptors: Vec<Descriptor>,
    /// The elites, in the archive's row order.
    pub elites: Vec<Elite>,
    /// `best.json`: the settings, kind of CPG and feedback every elite shares.
    pub base: GaitFile,
}

impl Repertoire {
    /// The repertoire in `dir`.
    ///
    /// # Errors
    /// A file that cannot be read, an archive whose header or rows are not a one-leg
    /// repertoire's, an archive with no elite.
    pub fn read(dir: &Path) -> Result<Self, AdaptError> {
        let archive = dir.join("archive.csv");
        let text = crate::files::read_capped(&archive, MAX_ARCHIVE_BYTES).map_err(|source| {
            AdaptError::File {
                path: archive.clone(),
                source,
            }
        })?;
        let (descriptors, elites) =
            parse_archive(&text).map_err(|message| AdaptError::Corrupt {
                path: archive.clone(),
                message,
            })?;
        let best = dir.join("best.json");
        let json = crate::files::read_capped(&best, MAX_GAIT_BYTES).map_err(|source| {
            AdaptError::File {
                path: best.clone(),
                source,
            }
        })?;
        let base = GaitFile::from_json(&json).map_err(|e| AdaptError::Corrupt {
            path: best.clone(),
            message: e.to_string(),
        })?;
        if !base.settings.robot.is_one_leg() {
            return Err(AdaptError::Corrupt {
                path: best,
                message: "a two-leg repertoire: adaptation on the bench is of one leg so far"
                    .into(),
            });
        }
        Ok(Self {
            descriptors,
            elites,
            base,
        })
    }

    /// Every elite's descriptors scaled into the unit box by the descriptors' documented
    /// ranges (values outside a range at its edge, as the archive's cells take them).
    pub fn unit_points(&self) -> Vec<Vec<f64>> {
        self.elites
            .iter()
            .map(|e| {
                e.measures
                    .iter()
                    .zip(&self.descriptors)
                    .map(|(&m, d)| {
                        let [lo, hi] = d.range();
                        ((m - lo) / (hi - lo)).clamp(0.0, 1.0)
                    })
                    .collect()
            })
            .collect()
    }
}

/// The descriptors and elites of an `archive.csv`'s text.
fn parse_archive(text: &str) -> Result<(Vec<Descriptor>, Vec<Elite>), String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("the file is empty: a repertoire run writes archive.csv with a header")?
        .split(',')
        .collect();
    let genes = gait::GENE_NAMES.len();
    let fixed = 1 + genes + 3;
    let expected: Vec<&str> = std::iter::once("cell")
        .chain(gait::GENE_NAMES)
        .chain(["j1", "violation", "distance"])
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
        return Err("the archive has no elite: run the repertoire longer".into());
    }
    Ok((descriptors, elites))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> String {
        let mut h = vec!["cell".to_string()];
        h.extend(gait::GENE_NAMES.iter().map(|s| s.to_string()));
        h.extend(
            [
                "j1",
                "violation",
                "distance",
                "duty_factor",
                "stride_frequency",
            ]
            .map(String::from),
        );
        h.join(",")
    }

    #[test]
    fn an_archive_parses_and_its_points_are_in_the_unit_box() {
        let row = |cell: usize, df: f64, sf: f64| {
            let mut v: Vec<String> = vec![cell.to_string()];
            v.extend(
                gait::Genome::EXAMPLE
                    .to_array()
                    .iter()
                    .map(|g| g.to_string()),
            );
            v.extend(["-100", "0", "NaN"].map(String::from));
            v.push(df.to_string());
            v.push(sf.to_string());
            v.join(",")
        };
        let text = format!("{}\n{}\n{}\n", header(), row(3, 0.5, 2.0), row(7, 0.9, 9.0));
        let (d, e) = parse_archive(&text).unwrap();
        assert_eq!(d, vec![Descriptor::DutyFactor, Descriptor::StrideFrequency]);
        assert_eq!(e.len(), 2);
        assert_eq!(e[1].cell, 7);
        assert_eq!(e[0].genes, gait::Genome::EXAMPLE.to_array().to_vec());
        assert!(e[0].distance.is_nan());
        let r = Repertoire {
            descriptors: d,
            elites: e,
            base: GaitFile::new(gait::Genome::EXAMPLE, gait::Settings::default()),
        };
        assert_eq!(r.unit_points(), vec![vec![0.5, 0.5], vec![0.9, 1.0]]);
    }

    proptest::proptest! {
        /// Any cut, any byte changed, any line dropped: an archive parses into elites of 12
        /// genes and one measure per descriptor, or is refused; it never panics.
        #[test]
        fn a_damaged_archive_parses_consistently_or_is_refused(
            cut in 0usize..4000,
            flips in proptest::collection::vec((0usize..4000, 0u8..=255), 0..6),
            drop_line in proptest::option::of(0usize..6),
        ) {
            let row = |cell: usize| {
                let mut v: Vec<String> = vec![cell.to_string()];
                v.extend(gait::Genome::EXAMPLE.to_array().iter().map(|g| g.to_string()));
                v.extend(["-100", "0", "0.5", "0.4", "1.5"].map(String::from));
                v.join(",")
            };
            let mut text = format!("{}\n{}\n{}\n{}\n", header(), row(1), row(2), row(3));
            if let Some(k) = drop_line {
                text = text
                    .lines()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, l)| format!("{l}\n"))
                    .collect();
            }
            let mut bytes = text.into_bytes();
            for (at, b) in flips {
                if let Some(x) = bytes.get_mut(at) {
                    *x = b;
                }
            }
            bytes.truncate(cut);
            let text = String::from_utf8_lossy(&bytes);
            if let Ok((d, elites)) = parse_archive(&text) {
                proptest::prop_assert!(!elites.is_empty());
                for e in &elites {
                    proptest::prop_assert_eq!(e.genes.len(), 12);
                    proptest::prop_assert_eq!(e.measures.len(), d.len());
                    proptest::prop_assert!(e.genes.iter().all(|g| g.is_finite()));
                }
            }
        }
    }

    #[test]
    fn a_bad_archive_says_what_is_wrong() {
        assert!(parse_archive("").unwrap_err().contains("empty"));
        assert!(parse_archive("cell,a,b\n").unwrap_err().contains("header"));
        let h = header();
        assert!(
            parse_archive(&format!("{h}\n"))
                .unwrap_err()
                .contains("no elite")
        );
        assert!(
            parse_archive(&format!("{h}\n1,2\n"))
                .unwrap_err()
                .contains("values")
        );
        let bad = h.replace("stride_frequency", "speed");
        assert!(
            parse_archive(&format!("{bad}\n"))
                .unwrap_err()
                .contains("`speed`")
        );
    }
}
