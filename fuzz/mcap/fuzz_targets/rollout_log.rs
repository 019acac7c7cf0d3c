//! Fuzz target: [`cpgwalk_fuzz_mcap::rollout_log`], whose doc says what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| cpgwalk_fuzz_mcap::rollout_log(data));
