//! The MCAP log reader's fuzz targets: the properties each checks are [`properties`]'s
//! functions, re-exported here for `fuzz_targets/*.rs`; `crates/cli/tests/fuzz_corpus.rs`
//! replays the saved corpus through the same file.

pub mod properties;

pub use properties::*;
