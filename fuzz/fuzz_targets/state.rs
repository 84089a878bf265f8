//! `mocaman inspect`'s state reader and evaluation on any text, with MOCA's model: JSON, or a
//! message naming the place; never a panic, and never a non-finite number printed.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

#[allow(dead_code, clippy::all)]
#[path = "../../src/inspect.rs"]
mod inspect;

/// What inspect.rs prints through (the command line's own module, standing in here).
#[allow(dead_code)]
mod output {
    pub fn stderr_line(_: &str) -> bool {
        true
    }
}

fn model() -> &'static mocaman_robot::Model {
    static MODEL: OnceLock<mocaman_robot::Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let cfg = mocaman_robot::RobotConfig::from_file(&root.join("robots/moca/moca.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        cfg.load_model(&root.join("robots/moca/moca.urdf"))
            .unwrap_or_else(|e| panic!("{e}"))
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(json) = inspect::evaluate(model(), Some("moca_ee"), text, "fuzz.json", None) {
        assert!(!json.contains("null"), "a non-finite result was printed");
    }
});
