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

/// Reads and validates a configuration file.
pub fn load(path: &Path) -> Result<EvolveConfig> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("cannot read config file {}: {e}", path.display())))?;
    let config: EvolveConfig = toml::from_str(&text).map_err(|e| {
        bad_input(format!(
            "config file {}: {}",
            path.display(),
            e.to_string().trim_end()
        ))
    })?;
    validate(&config).map_err(|e| bad_input(format!("config file {}: {e}", path.display())))?;
    Ok(config)
}

/// Checks that a configuration can run: settings, search box, optimiser and stop criteria.
pub fn validate(config: &EvolveConfig) -> std::result::Result<(), String> {
    config.problem().map_err(|e| e.to_string())?;
    config.strategy(0).map_err(|e| describe_ga_error(&e))?;
    config.stop.validate().map_err(|e| format!("stop: {e}"))?;
    Ok(())
}

/// A GA error with gene indices turned into gene names (`gene 3` → `search_box.hip.tau_m`).
pub fn describe_ga_error(e: &ga::GaError) -> String {
    let text = e.to_string();
    for (i, name) in gait::GENE_NAMES.iter().enumerate().rev() {
        let needle = format!("gene {i}");
        if let Some(pos) = text.find(&needle) {
            let end = pos + needle.len();
            // Only a whole number: "gene 1" must not match inside "gene 10".
            if !text[end..].starts_with(|c: char| c.is_ascii_digit()) {
                return format!("{}search_box.{name}{}", &text[..pos], &text[end..]);
            }
        }
    }
    text
}
