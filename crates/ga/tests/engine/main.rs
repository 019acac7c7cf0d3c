//! Integration tests of the evolution engine: convergence on standard
//! problems, determinism across thread counts, checkpoint/resume, bad
//! configurations, NaN handling and operator properties; the
//! quality-diversity archives and strategies.

mod checkpoint;
mod common;
mod config_errors;
mod convergence;
mod determinism;
mod nsga2;
mod properties;
mod qd;
