#![no_main]
//! Fuzz target `model_folder`: see `ftrnav_tests::fuzz::model_folder`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::model_folder(data);
});
