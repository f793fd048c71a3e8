//! Both parsers and the printer on arbitrary bytes: no panic, and printing a parsed pattern
//! parses back to the same tree.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pathspace_paths::{Names, parse, parse_lpe, print};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let names = Names::permissive();
    if let Ok(p) = parse(text, &names) {
        let printed = print(&p, &names);
        assert_eq!(parse(&printed, &names).as_ref(), Ok(&p), "{printed}");
    }
    let _ = parse_lpe(text, &names);
});
