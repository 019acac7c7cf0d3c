//! A joint's genes, or anything per gene, as files write them: by the gene names of every
//! kind of CPG ([`cpg::CpgKind::gene_names`]), one optional field per name, so one struct
//! reads and writes every kind. `genome::file` keeps values in it, `search_box::file`
//! ranges.

use core::fmt;

use cpg::CpgKind;

/// Every gene name of every kind, in one table; a joint's entry has its kind's six.
const NAMES: [&str; 15] = [
    "A", "A_f", "tau_s", "tau_m", "sigma_f", "sigma_s", "tau_r", "tau_a", "beta", "gain", "offset",
    "mu", "gamma", "omega0", "scale",
];

/// One joint's `T` per gene, by name; a file gives those of its kind.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(
    non_snake_case,
    reason = "the genes keep their equations' names, as in gait files"
)]
pub(crate) struct GeneFields<T> {
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    A: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    A_f: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    tau_s: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    tau_m: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    sigma_f: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    sigma_s: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    tau_r: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    tau_a: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    beta: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    gain: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    offset: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    mu: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    gamma: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    omega0: Option<T>,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    scale: Option<T>,
}

fn none<T>() -> Option<T> {
    None
}

impl<T> Default for GeneFields<T> {
    fn default() -> Self {
        Self {
            A: None,
            A_f: None,
            tau_s: None,
            tau_m: None,
            sigma_f: None,
            sigma_s: None,
            tau_r: None,
            tau_a: None,
            beta: None,
            gain: None,
            offset: None,
            mu: None,
            gamma: None,
            omega0: None,
            scale: None,
        }
    }
}

/// A field named for a gene the kind does not have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Foreign(pub &'static str);

impl<T> GeneFields<T> {
    /// The slots in [`NAMES`]' order.
    fn slots(&mut self) -> [&mut Option<T>; 15] {
        [
            &mut self.A,
            &mut self.A_f,
            &mut self.tau_s,
            &mut self.tau_m,
            &mut self.sigma_f,
            &mut self.sigma_s,
            &mut self.tau_r,
            &mut self.tau_a,
            &mut self.beta,
            &mut self.gain,
            &mut self.offset,
            &mut self.mu,
            &mut self.gamma,
            &mut self.omega0,
            &mut self.scale,
        ]
    }

    /// `values` in `cpg`'s gene order, by name.
    pub(crate) fn of(cpg: CpgKind, values: [T; 6]) -> Self {
        let mut fields = Self::default();
        let slots = fields.slots();
        for (name, value) in cpg.gene_names().into_iter().zip(values) {
            if let Some(i) = NAMES.iter().position(|&n| n == name) {
                *slots[i] = Some(value);
            }
        }
        fields
    }

    /// The values in `cpg`'s gene order (`None` where the file left a gene out), or the
    /// first field named for a gene `cpg` does not have.
    pub(crate) fn into_kind(mut self, cpg: CpgKind) -> Result<[Option<T>; 6], Foreign> {
        let names = cpg.gene_names();
        let mut values = [const { None }; 6];
        for (i, slot) in self.slots().into_iter().enumerate() {
            match (names.iter().position(|&n| n == NAMES[i]), slot.take()) {
                (Some(k), value) => values[k] = value,
                (None, Some(_)) => return Err(Foreign(NAMES[i])),
                (None, None) => {}
            }
        }
        Ok(values)
    }
}

/// A kind's gene names, comma-separated.
pub(crate) struct GeneNames(pub CpgKind);

impl fmt::Display for GeneNames {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, name) in self.0.gene_names().iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(name)?;
        }
        Ok(())
    }
}

/// Whether `cpg` is the default kind, which files leave out.
pub(crate) fn is_rowat_selverston(cpg: &CpgKind) -> bool {
    *cpg == CpgKind::RowatSelverston
}
