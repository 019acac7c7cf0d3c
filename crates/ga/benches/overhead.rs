//! Placeholder; the overhead benchmark follows.
fn main() {}
