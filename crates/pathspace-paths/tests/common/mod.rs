//! Hand-written paths for tests, read without the crate's parser: whitespace-separated vertex
//! tokens, light first, each a kind letter, an optional `^R` / `^T` and an optional `_name`
//! (an object name of the given table, or a decimal id), then optionally `@R` for each named
//! region it lies in. Scattering vertices without an event are reflections; lights and the
//! eye have none.

use pathspace_paths::{Event, Kind, NO_OBJECT, Names, Token};

/// The tokens of `text`, e.g. `"L_key S^T_glass S^T_glass D_floor E"`.
#[allow(dead_code)]
pub fn path(text: &str, names: &Names) -> Vec<Token> {
    path_in_regions(text, names)
        .into_iter()
        .map(|(t, _)| t)
        .collect()
}

/// The tokens of `text` with the regions each lies in, e.g. `"L D_floor@P E"`.
pub fn path_in_regions(text: &str, names: &Names) -> Vec<(Token, Vec<u32>)> {
    text.split_whitespace()
        .map(|v| {
            let mut parts = v.split('@');
            let v = parts.next().unwrap();
            let regions: Vec<u32> = parts
                .map(|r| {
                    names
                        .region(r)
                        .unwrap_or_else(|| panic!("unknown region {r} in {text}"))
                })
                .collect();
            let (head, object) = match v.split_once('_') {
                Some((h, o)) => (
                    h,
                    names
                        .object(o)
                        .unwrap_or_else(|| panic!("unknown object {o} in {text}")),
                ),
                None => (v, NO_OBJECT),
            };
            let (kind, event) = head.split_at(1);
            let kind = match kind {
                "L" => Kind::L,
                "E" => Kind::E,
                "D" => Kind::D,
                "G" => Kind::G,
                "S" => Kind::S,
                _ => panic!("bad kind in {v} of {text}"),
            };
            let event = match (event, kind) {
                ("^R", _) => Event::R,
                ("^T", _) => Event::T,
                ("", Kind::L | Kind::E) => Event::None,
                ("", _) => Event::R,
                _ => panic!("bad event in {v} of {text}"),
            };
            (Token::new(kind, event, object), regions)
        })
        .collect()
}
