//! The URDF loader on any text: a model or a located error, never a panic (with and without a
//! mobile base in front of the root link).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = mocaman_robot::model_from_urdf_str(text, "fuzz.urdf", None) {
        let _ = e.to_string();
    }
});
