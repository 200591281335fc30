#![no_main]
//! Fuzz target `log_mcap`: see `ftrnav_tests::fuzz::log_mcap`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::log_mcap(data);
});
