//! The task loader on any text: a checked tree or diagnostics (each rendered), never a panic.
//! A loaded tree is also built into leaves and exported, the paths a loaded tree goes on.
//! Subtrees resolve in an empty folder, so the fuzzer reads no file.
#![no_main]
use libfuzzer_sys::fuzz_target;
use mocaman_behaviours::Registry;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let empty = std::env::temp_dir().join("mocaman-fuzz-empty");
    let _ = std::fs::create_dir_all(&empty);
    match mocaman_tree::load_str("fuzz.ron", text, &empty, &Registry) {
        Ok(spec) => {
            let _ = mocaman_behaviours::build(&spec);
            let _ = mocaman_tree::export::to_dot(&spec);
            let _ = mocaman_tree::export::to_btcpp_xml(&spec);
        }
        Err(ds) => {
            for d in ds {
                let _ = d.to_string();
            }
        }
    }
});
