//! A `cpgwalk repertoire` run's folder as adaptation reads it: `archive.csv` (its format is
//! `gait::archive_file`'s, which writes and parses it: one row per elite of a one-leg
//! repertoire) and `best.json` (the gait whose settings every elite shares).

use std::path::Path;

use gait::Descriptor;
use gait::archive_file::{self, Elite};
use gait::file::GaitFile;

use super::AdaptError;

/// The largest `archive.csv` read (bytes): a million elites of 18 numbers.
const MAX_ARCHIVE_BYTES: u64 = 1 << 30;
/// The largest `best.json` read (bytes).
const MAX_GAIT_BYTES: u64 = 1 << 20;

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
        let archive = dir.join(archive_file::FILE_NAME);
        let text = crate::files::read_capped(&archive, MAX_ARCHIVE_BYTES).map_err(|source| {
            AdaptError::File {
                path: archive.clone(),
                source,
            }
        })?;
        let (descriptors, elites) =
            archive_file::parse(&text).map_err(|message| AdaptError::Corrupt {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_points_are_the_descriptors_in_the_unit_box() {
        let elite = |cell: usize, df: f64, sf: f64| Elite {
            cell,
            genes: gait::Genome::EXAMPLE.to_array().to_vec(),
            j1: -100.0,
            violation: 0.0,
            distance: f64::NAN,
            measures: vec![df, sf],
        };
        let r = Repertoire {
            descriptors: vec![Descriptor::DutyFactor, Descriptor::StrideFrequency],
            elites: vec![elite(3, 0.5, 2.0), elite(7, 0.9, 9.0)],
            base: GaitFile::new(gait::Genome::EXAMPLE, gait::Settings::default()),
        };
        assert_eq!(r.unit_points(), vec![vec![0.5, 0.5], vec![0.9, 1.0]]);
    }
}
