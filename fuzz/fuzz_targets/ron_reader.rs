//! The positioned RON reader: any bytes give a value or a located error, never a panic, and
//! every position it reports lies inside the text.
#![no_main]
use libfuzzer_sys::fuzz_target;
use mocaman_tree::ron_reader;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for parsed in [ron_reader::parse(text), ron_reader::parse_positions(text)] {
        match parsed {
            Ok(v) => assert!(v.pos.offset <= text.len()),
            Err(e) => {
                assert!(e.pos.offset <= text.len());
                assert!(e.pos.line as usize <= text.lines().count() + 1);
            }
        }
    }
    let _ = ron_reader::begins_with_ident(text, "Tree");
});
