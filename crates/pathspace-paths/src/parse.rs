//! Parser of the extended Heckbert notation (DESIGN.md, "The path notation"):
//!
//! ```text
//! pattern := alt            alt := seq ('|' seq)*        seq := rep+
//! rep     := atom ('*' | '+' | '?' | '{' n (',' m?)? '}')*
//! atom    := '(' alt ')' | vertex
//! vertex  := kinds event? object? region?
//! kinds   := 'L' | 'E' | 'D' | 'G' | 'S' | 'X' | '[' '^'? ('D'|'G'|'S')+ ']'
//! event   := '^R' | '^T'
//! object  := '_' (id | name | '{' name with spaces '}' | '!' object)
//! region  := '@' name
//! ```
//!
//! Recursive descent over bytes; every failure is a [`PatternError`] with its column.

use crate::ast::{KindSet, Node, ObjectSet, Pattern, VertexPred};
use crate::error::PatternError;
use crate::grammar::{Cursor, Syntax, parse_all};
use crate::names::Names;
use crate::token::{Event, Kind};

pub use crate::grammar::MAX_REPEAT;

/// Parse a pattern in Heckbert notation.
pub fn parse(input: &str, names: &Names) -> Result<Pattern, PatternError> {
    let mut p = Parser {
        c: Cursor::new(input),
        names,
    };
    let root = parse_all(&mut p, "a vertex, '|', ')' or a repetition")?;
    Ok(Pattern { root })
}

/// Characters of a bare object or region name.
pub(crate) fn is_name_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'-' | b'.')
}

/// A name as written after '_': bare when it can be, else in braces.
fn braced(name: &str) -> String {
    if !name.is_empty() && name.bytes().all(is_name_char) {
        name.to_string()
    } else {
        format!("{{{name}}}")
    }
}

struct Parser<'a> {
    c: Cursor<'a>,
    names: &'a Names,
}

impl<'a> Syntax<'a> for Parser<'a> {
    fn cursor(&mut self) -> &mut Cursor<'a> {
        &mut self.c
    }
    fn element(&mut self) -> Result<Node, PatternError> {
        self.vertex().map(Node::Vertex)
    }
    fn expected_element(&self) -> &'static str {
        "a vertex kind (L, E, D, G, S, X), '[' or '('"
    }
}

impl Parser<'_> {
    fn vertex(&mut self) -> Result<VertexPred, PatternError> {
        let kinds = match self.c.peek() {
            Some(b'L') => KindSet::of(Kind::L),
            Some(b'E') => KindSet::of(Kind::E),
            Some(b'D') => KindSet::of(Kind::D),
            Some(b'G') => KindSet::of(Kind::G),
            Some(b'S') => KindSet::of(Kind::S),
            Some(b'X') => KindSet::X,
            Some(b'[') => {
                self.c.pos += 1;
                let negated = self.c.peek() == Some(b'^');
                if negated {
                    self.c.pos += 1;
                }
                let mut set = 0u8;
                loop {
                    match self.c.peek() {
                        Some(b'D') => set |= KindSet::of(Kind::D).0,
                        Some(b'G') => set |= KindSet::of(Kind::G).0,
                        Some(b'S') => set |= KindSet::of(Kind::S).0,
                        Some(b']') if set != 0 => break,
                        _ => {
                            return Err(self.c.err(if set == 0 {
                                "D, G or S in the class"
                            } else {
                                "D, G, S or ']'"
                            }));
                        }
                    }
                    self.c.pos += 1;
                }
                let set = if negated { KindSet::X.0 & !set } else { set };
                if set == 0 {
                    return Err(self.c.err("a class that leaves some kind (D, G, S)"));
                }
                KindSet(set)
            }
            _ => return Err(self.not_a_vertex(self.c.pos)),
        };
        self.c.pos += 1;
        let mut v = VertexPred::kinds(kinds);
        if self.c.peek() == Some(b'^') {
            self.c.pos += 1;
            v.event = Some(match self.c.peek() {
                Some(b'R') => Event::R,
                Some(b'T') => Event::T,
                Some(c @ (b'r' | b't')) => {
                    return Err(PatternError::hint(
                        self.c.pos,
                        &(c as char).to_string(),
                        format!(
                            "events are capital letters: ^{}",
                            c.to_ascii_uppercase() as char
                        ),
                    ));
                }
                _ => return Err(self.c.err("R or T after '^'")),
            });
            self.c.pos += 1;
        }
        if self.c.peek() == Some(b'_') {
            let underscore = self.c.pos;
            self.c.pos += 1;
            v.object = Some(self.object()?);
            if self.c.peek() == Some(b'^') && v.event.is_none() {
                let s = self.c.s;
                let event = s[self.c.pos..].chars().take(2).collect::<String>();
                let kind = &s[..underscore];
                let kind = &kind[kind
                    .rfind(|c: char| c.is_ascii_whitespace() || "()|".contains(c))
                    .map_or(0, |i| i + 1)..];
                return Err(PatternError::hint(
                    self.c.pos,
                    &format!("'{event}'"),
                    format!(
                        "the event comes before the object: {kind}{event}{}",
                        &s[underscore..self.c.pos]
                    ),
                ));
            }
        }
        if self.c.peek() == Some(b'@') {
            self.c.pos += 1;
            let start = self.c.pos;
            let name = self.bare_name("a region name after '@'")?;
            v.region = Some(
                self.names
                    .region(&name)
                    .ok_or_else(|| PatternError::UnknownName {
                        column: start + 1,
                        what: "region",
                        name,
                        suggestions: vec![],
                    })?,
            );
        }
        Ok(v)
    }

    /// The error for what stands at `pos` where a vertex should begin, with a hint where the
    /// mistake is a familiar one (LPE spellings, object names without '_').
    fn not_a_vertex(&self, pos: usize) -> PatternError {
        let s = self.c.s;
        let b = s.as_bytes();
        // The vertex just before, when the mistake is about its object.
        let vertex = match self.c.previous(pos) {
            Some(k @ (b'L' | b'E' | b'D' | b'G' | b'S' | b'X')) => (k as char).to_string(),
            _ => String::new(),
        };
        match b.get(pos).copied() {
            Some(b'\'' | b'"') => {
                let name = self.c.quoted_at(pos).unwrap_or_default();
                let q = b[pos] as char;
                PatternError::hint(
                    pos,
                    &format!("{q}{name}{q}"),
                    format!(
                        "object names in Heckbert patterns follow their vertex after '_', without quotes: {vertex}_{}",
                        braced(name)
                    ),
                )
            }
            Some(b'<') => PatternError::hint(
                pos,
                "'<'",
                "events in angle brackets are LPE syntax: Heckbert patterns write <R D 'floor'> as D^R_floor",
            ),
            Some(b'.') => PatternError::hint(
                pos,
                "'.'",
                "Heckbert patterns write any scattering vertex as X ('.' is LPE syntax)",
            ),
            Some(c) if c.is_ascii_alphanumeric() => {
                let word: String = b[pos..]
                    .iter()
                    .take_while(|c| is_name_char(**c))
                    .map(|&c| c as char)
                    .collect();
                let hint = match word.as_str() {
                    "C" => "Heckbert patterns write the eye as E (C is the camera of LPEs)".into(),
                    w @ ("l" | "e" | "d" | "g" | "s" | "x") => {
                        format!("vertex kinds are capital letters: {}", w.to_uppercase())
                    }
                    w => format!("object names follow their vertex after '_': {vertex}_{w}"),
                };
                PatternError::hint(pos, &word, hint)
            }
            _ => self.c.err("a vertex kind (L, E, D, G, S, X)"),
        }
    }

    fn bare_name(&mut self, expected: &str) -> Result<String, PatternError> {
        let start = self.c.pos;
        while self.c.peek().is_some_and(is_name_char) {
            self.c.pos += 1;
        }
        if self.c.pos == start {
            return Err(self.c.err(expected));
        }
        Ok(self.c.s[start..self.c.pos].to_string())
    }

    fn object(&mut self) -> Result<ObjectSet, PatternError> {
        if self.c.peek() == Some(b'!') {
            self.c.pos += 1;
            let mut inner = self.object()?;
            inner.negated = !inner.negated;
            return Ok(inner);
        }
        let start = self.c.pos;
        let name = if self.c.peek() == Some(b'{') {
            self.c.pos += 1;
            let begin = self.c.pos;
            while self.c.peek().is_some_and(|c| c != b'}') {
                self.c.pos += 1;
            }
            if self.c.peek() != Some(b'}') {
                return Err(self.c.err("'}' closing the object name"));
            }
            let name = self.c.s[begin..self.c.pos].to_string();
            self.c.pos += 1;
            if name.is_empty() {
                return Err(PatternError::syntax(
                    self.c.s,
                    begin,
                    "an object name inside '{}'",
                ));
            }
            name
        } else {
            if let Some(q) = self.c.quoted_at(self.c.pos) {
                let quote = self.c.s.as_bytes()[self.c.pos] as char;
                return Err(PatternError::hint(
                    self.c.pos,
                    &format!("{quote}{q}{quote}"),
                    format!("object names after '_' take no quotes: _{}", braced(q)),
                ));
            }
            let name = self.bare_name("an object name or id after '_'")?;
            return self
                .names
                .object_set(&name, start + 1)
                .map_err(|e| self.name_with_spaces(start, &name).unwrap_or(e));
        };
        self.names.object_set(&name, start + 1)
    }

    /// When an unknown bare name at `start` and the words after it form a known name with
    /// spaces, the error that says to put it in braces.
    fn name_with_spaces(&self, start: usize, name: &str) -> Option<PatternError> {
        let b = self.c.s.as_bytes();
        let mut end = start + name.len();
        let mut candidate = name.to_string();
        for _ in 0..4 {
            if b.get(end) != Some(&b' ') {
                return None;
            }
            let word: String = b[end + 1..]
                .iter()
                .take_while(|c| is_name_char(**c))
                .map(|&c| c as char)
                .collect();
            if word.is_empty() {
                return None;
            }
            candidate = format!("{candidate} {word}");
            end += 1 + word.len();
            // An unknown name is an error only when the table is not permissive, so looking
            // the candidate up does not invent it.
            if self.names.object(&candidate).is_some() {
                // The vertex as written up to the name: `D_`, `D^R_!`.
                let before = &self.c.s[..start];
                let vertex = &before[before
                    .rfind(|c: char| c.is_ascii_whitespace() || "()|".contains(c))
                    .map_or(0, |i| i + 1)..];
                return Some(PatternError::hint(
                    start,
                    &candidate,
                    format!("names with spaces go in braces: {vertex}{{{candidate}}}"),
                ));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Names {
        Names::new(
            vec![
                "key".into(),
                "glass".into(),
                "floor".into(),
                "red wall".into(),
            ],
            vec!["P".into()],
        )
    }

    #[test]
    fn parses_the_design_example() {
        let p = parse("L_key S^T_glass S^T_glass X@P E", &names()).unwrap();
        let Node::Seq(items) = &p.root else {
            panic!("{p:?}")
        };
        assert_eq!(items.len(), 5);
        let Node::Vertex(v) = &items[1] else { panic!() };
        assert_eq!(
            (v.kinds, v.event, v.object.as_ref().map(|o| o.ids.clone())),
            (KindSet::of(Kind::S), Some(Event::T), Some(vec![1]))
        );
        let Node::Vertex(v) = &items[3] else { panic!() };
        assert_eq!((v.kinds, v.region), (KindSet::X, Some(0)));
    }

    #[test]
    fn errors_name_column_found_and_expected() {
        let e = parse("L S+ D%", &names()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "expected a vertex kind (L, E, D, G, S, X) at column 7, found '%'"
        );
        let e = parse("L D_flor E", &names()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown object 'flor' at column 5 (did you mean 'floor'?)"
        );
        assert!(
            parse("L (D", &names())
                .unwrap_err()
                .to_string()
                .contains("expected ')' at column 5")
        );
        assert!(parse("L D{3,1}", &names()).is_err());
        assert!(parse("", &names()).is_err());
        assert!(parse("L [^DGS]", &names()).is_err());
    }

    #[test]
    fn errors_hint_at_familiar_mistakes() {
        let err = |s: &str| parse(s, &names()).unwrap_err().to_string();
        assert_eq!(
            err("L D floor E"),
            "object names follow their vertex after '_': D_floor (column 5, found floor)"
        );
        assert_eq!(
            err("L D 'floor' E"),
            "object names in Heckbert patterns follow their vertex after '_', without quotes: D_floor (column 5, found 'floor')"
        );
        assert_eq!(
            err("L D_'red wall' E"),
            "object names after '_' take no quotes: _{red wall} (column 5, found 'red wall')"
        );
        assert_eq!(
            err("L D_red wall E"),
            "names with spaces go in braces: D_{red wall} (column 5, found red wall)"
        );
        assert_eq!(
            err("C D L"),
            "Heckbert patterns write the eye as E (C is the camera of LPEs) (column 1, found C)"
        );
        assert_eq!(
            err("L <R D> E"),
            "events in angle brackets are LPE syntax: Heckbert patterns write <R D 'floor'> as D^R_floor (column 3, found '<')"
        );
        assert_eq!(
            err("L . E"),
            "Heckbert patterns write any scattering vertex as X ('.' is LPE syntax) (column 3, found '.')"
        );
        assert_eq!(
            err("L d E"),
            "vertex kinds are capital letters: D (column 3, found d)"
        );
        assert_eq!(
            err("L D^t E"),
            "events are capital letters: ^T (column 5, found t)"
        );
        // An unknown name that no following words complete is still an unknown name.
        assert!(err("L D_red E").starts_with("unknown object 'red' at column 5"));
        assert_eq!(
            err("L D_floor^T E"),
            "the event comes before the object: D^T_floor (column 10, found '^T')"
        );
    }

    #[test]
    fn names_with_spaces_ids_and_negation() {
        let p = parse("L D_{red wall} D_!3 D_2 E", &names()).unwrap();
        let Node::Seq(items) = &p.root else { panic!() };
        let objs: Vec<_> = items[1..4]
            .iter()
            .map(|n| match n {
                Node::Vertex(v) => v.object.clone().unwrap(),
                _ => panic!(),
            })
            .collect();
        assert_eq!(
            objs[0],
            ObjectSet {
                ids: vec![3],
                negated: false
            }
        );
        assert_eq!(
            objs[1],
            ObjectSet {
                ids: vec![3],
                negated: true
            }
        );
        assert_eq!(
            objs[2],
            ObjectSet {
                ids: vec![2],
                negated: false
            }
        );
    }
}
