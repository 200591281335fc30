#![no_main]
//! Fuzz target `pgm`: see `ftrnav_tests::fuzz::pgm`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::pgm(data);
});
