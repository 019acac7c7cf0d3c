//! The evolve configuration file (TOML): every model, pulse, search box, optimiser and stop
//! setting, i.e. a serialised `gait::EvolveConfig`. Missing keys take the defaults; unknown
//! keys are errors.

use std::path::Path;

use anyhow::Result;
use gait::EvolveConfig;

use crate::args::ConfigArgs;
use crate::failure::bad_input;

/// Header of the TOML that `cpgwalk config` prints.
const HEADER: &str = "\
# cpgwalk evolve configuration: every setting with its default.
# Use it with `cpgwalk evolve --config FILE`; command-line flags override it.
# Delete what you do not change: missing keys take these defaults, unknown keys are errors.
# Without a [strategy] table the cost picks the optimiser: the GA for j1, NSGA-II for j2.
# The leg model: add `model = \"dynamic\"` under [settings] for the kinetic model
# (docs/dynamics.md), its bench in [settings.bench] (the bench file's tables, e.g.
# [settings.bench.carriage]; missing fields take the nominal bench).
";

/// `cpgwalk config`: prints the default configuration.
pub fn print_default(_: ConfigArgs) -> Result<()> {
    use std::io::Write;
    let text = to_toml(&EvolveConfig::default())?;
    let mut out = std::io::stdout().lock();
    out.write_all(HEADER.as_bytes())?;
    out.write_all(text.as_bytes())?;
    Ok(())
}

/// The configuration as TOML.
pub fn to_toml(config: &EvolveConfig) -> Result<String> {
    Ok(toml::to_string_pretty(config)?)
}

/// Reads and validates a configuration file; also says whether the file names an optimiser
/// (a `[strategy]` table), so that the cost may pick it when it does not.
pub fn load(path: &Path) -> Result<(EvolveConfig, bool)> {
    let text = crate::output::read_capped(path, crate::output::MAX_INPUT_BYTES)
        .map_err(|e| bad_input(format!("cannot read config file {}: {e}", path.display())))?;
    let config: EvolveConfig = toml::from_str(&text).map_err(|e| {
        bad_input(format!(
            "config file {}: {}",
            path.display(),
            e.to_string().trim_end()
        ))
    })?;
    validate(&config).map_err(|e| bad_input(format!("config file {}: {e}", path.display())))?;
    let names_strategy = text
        .parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("strategy"));
    Ok((config, names_strategy))
}

/// Checks that a configuration can run within every limit (see `gait::limits`): settings,
/// search box, optimiser and stop criteria.
pub fn validate(config: &EvolveConfig) -> std::result::Result<(), String> {
    config.validate().map_err(|e| e.to_string())
}

pub use gait::describe_ga_error;
