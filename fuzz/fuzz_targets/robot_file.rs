//! Fuzz target: [`cpgwalk_fuzz::robot_file`], whose doc says what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| cpgwalk_fuzz::robot_file(data));
