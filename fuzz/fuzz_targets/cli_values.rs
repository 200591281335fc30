#![no_main]
//! Fuzz target `cli_values`: see `ftrnav_tests::fuzz::cli_values`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::cli_values(data);
});
