#![no_main]
//! Fuzz target `dataset_mcap`: see `ftrnav_tests::fuzz::dataset_mcap`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::dataset_mcap(data);
});
