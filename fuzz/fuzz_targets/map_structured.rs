#![no_main]
//! Fuzz target `map_structured`: see `ftrnav_tests::fuzz::map_structured`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::map_structured(data);
});
