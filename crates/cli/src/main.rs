//! The cpgwalk binary.
fn main() {}
