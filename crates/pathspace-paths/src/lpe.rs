//! OSL light path expressions (eye → light, as OSL, RenderMan, Arnold and Karma write them),
//! parsed into the same tree as the Heckbert notation and reversed to light → eye.
//!
//! | LPE                      | meaning                                   | Heckbert            |
//! |--------------------------|-------------------------------------------|---------------------|
//! | `C`                      | the camera                                | `E`                 |
//! | `L`                      | any light                                 | `L`                 |
//! | `O`, `B`                 | emissive surface, background light        | `L_obj` (the set)   |
//! | `D`, `G`, `S`            | `<.D>` etc.: that scattering, any event   | `D`, `G`, `S`       |
//! | `R`, `T`                 | `<R.>`, `<T.>`                            | `X^R`, `X^T`        |
//! | `<R D 'floor'>`          | event type, scattering, label             | `D^R_floor`         |
//! | `'name'`                 | any event on object `name`                | `(L|E|X)_name`      |
//! | `.`                      | any one event                             | `(L|E|X)`           |
//! | `[DG]`, `[^S]`           | sets of single events                     | `[DG]`, `[DG]`      |
//! | `\| ( ) * + ? {n,m}`     | as in regular expressions                 | the same            |
//!
//! `s` (straight, i.e. null scattering) is accepted and matches nothing: pathspace creates no
//! vertices at index-matched boundaries.
//!
//! As in OSL, where every expression runs from the camera to a light, an alternative whose
//! light end can be a light is read as ending there: a bare label (`... 'key'`), `.` or a set
//! holding `L` at the end stands for the light (`L_key`, `L`), not for a scattering vertex
//! somewhere before it; likewise an alternative whose camera end can be the camera starts
//! there. An alternative whose light end cannot be a light (`C <R S 'mirror'>`) is a prefix
//! filter, anchored like a Heckbert pattern.

use crate::anchor::{begin_with, end_with};
use crate::ast::{KindSet, Node, ObjectSet, Pattern, VertexPred};
use crate::error::PatternError;
use crate::grammar::{Cursor, Syntax, parse_all};
use crate::names::Names;
use crate::parse::is_name_char;
use crate::token::{Event, Kind};

/// Parse an OSL light path expression into a light → eye pattern.
pub fn parse_lpe(input: &str, names: &Names) -> Result<Pattern, PatternError> {
    let mut p = Lpe {
        c: Cursor::new(input),
        names,
    };
    let root = parse_all(&mut p, "an event, '|', ')' or a repetition")?.reversed();
    let mut alts: Vec<Node> = root
        .alternatives()
        .into_iter()
        .map(|alt| end_with(&begin_with(alt, Kind::L), Kind::E))
        .collect();
    let root = if alts.len() == 1 {
        alts.pop().unwrap()
    } else {
        Node::Alt(alts)
    };
    Ok(Pattern { root })
}

struct Lpe<'a> {
    c: Cursor<'a>,
    names: &'a Names,
}

impl<'a> Syntax<'a> for Lpe<'a> {
    fn cursor(&mut self) -> &mut Cursor<'a> {
        &mut self.c
    }
    fn element(&mut self) -> Result<Node, PatternError> {
        self.atom()
    }
    fn expected_element(&self) -> &'static str {
        "an event (C, L, O, B, D, G, S, R, T, '.', '<', '[', a 'label' or '(')"
    }
}

const NOTHING: KindSet = KindSet(0);

/// Whether `rest` begins with a one-letter event on its own (the next event, after an event in
/// angle brackets that lacks its '>').
fn is_event_letter(rest: &str) -> bool {
    let b = rest.as_bytes();
    matches!(
        b.first(),
        Some(b'C' | b'L' | b'O' | b'B' | b'D' | b'G' | b'S' | b's' | b'R' | b'T')
    ) && !b.get(1).copied().is_some_and(is_name_char)
}

impl Lpe<'_> {
    fn atom(&mut self) -> Result<Node, PatternError> {
        match self.c.peek() {
            Some(b'<') => {
                let open = self.c.pos;
                self.c.pos += 1;
                let v = self.event_body()?;
                if self.c.peek() != Some(b'>') {
                    return Err(self.unclosed_event(open));
                }
                self.c.pos += 1;
                Ok(Node::Vertex(v))
            }
            Some(b'[') => {
                self.c.pos += 1;
                let negated = self.c.peek() == Some(b'^');
                if negated {
                    self.c.pos += 1;
                }
                let mut alts: Vec<VertexPred> = vec![];
                while self.c.peek() != Some(b']') {
                    alts.push(self.single_event()?);
                }
                if alts.is_empty() {
                    return Err(self.c.err("an event inside '[]'"));
                }
                self.c.pos += 1;
                if negated {
                    // Only kind classes can be complemented: [^S] = the other scattering kinds.
                    let mut set = 0;
                    for a in &alts {
                        if a.event.is_some() || a.object.is_some() || a.kinds.0 & !KindSet::X.0 != 0
                        {
                            return Err(self.c.err("only D, G and S inside '[^...]'"));
                        }
                        set |= a.kinds.0;
                    }
                    return Ok(Node::Vertex(VertexPred::kinds(KindSet(
                        KindSet::X.0 & !set,
                    ))));
                }
                if alts
                    .iter()
                    .all(|a| a.event.is_none() && a.object.is_none() && a.region.is_none())
                {
                    let set = alts.iter().fold(0, |s, a| s | a.kinds.0);
                    return Ok(Node::Vertex(VertexPred::kinds(KindSet(set))));
                }
                Ok(Node::Alt(alts.into_iter().map(Node::Vertex).collect()))
            }
            _ => self.single_event().map(Node::Vertex),
        }
    }

    fn label(&mut self) -> Result<ObjectSet, PatternError> {
        // At an opening quote.
        self.c.pos += 1;
        let start = self.c.pos;
        while self.c.peek().is_some_and(|c| c != b'\'') {
            self.c.pos += 1;
        }
        if self.c.peek() != Some(b'\'') {
            return Err(self.c.err("the ' closing the label"));
        }
        let name = self.c.s[start..self.c.pos].to_string();
        self.c.pos += 1;
        self.names.object_set(&name, start + 1)
    }

    fn light_set(&self, ids: &[u32]) -> ObjectSet {
        let mut ids = ids.to_vec();
        ids.sort_unstable();
        ids.dedup();
        ObjectSet {
            ids,
            negated: false,
        }
    }

    /// One event written without `<>`.
    fn single_event(&mut self) -> Result<VertexPred, PatternError> {
        let c = self.c.peek().ok_or_else(|| self.c.err("an event"))?;
        let v = match c {
            b'C' => VertexPred::kinds(KindSet::of(Kind::E)),
            b'L' => VertexPred::kinds(KindSet::of(Kind::L)),
            b'O' => VertexPred {
                object: Some(self.light_set(self.names.emissive())),
                ..VertexPred::kinds(KindSet::of(Kind::L))
            },
            b'B' => VertexPred {
                object: Some(self.light_set(self.names.background())),
                ..VertexPred::kinds(KindSet::of(Kind::L))
            },
            b'D' => VertexPred::kinds(KindSet::of(Kind::D)),
            b'G' => VertexPred::kinds(KindSet::of(Kind::G)),
            b'S' => VertexPred::kinds(KindSet::of(Kind::S)),
            b's' => VertexPred::kinds(NOTHING),
            b'R' => VertexPred {
                event: Some(Event::R),
                ..VertexPred::kinds(KindSet::X)
            },
            b'T' => VertexPred {
                event: Some(Event::T),
                ..VertexPred::kinds(KindSet::X)
            },
            b'.' => VertexPred::kinds(KindSet::ANY),
            b'\'' => {
                let o = self.label()?;
                return Ok(VertexPred {
                    object: Some(o),
                    ..VertexPred::kinds(KindSet::ANY)
                });
            }
            _ => return Err(self.not_an_event(self.c.pos)),
        };
        self.c.pos += 1;
        Ok(v)
    }

    /// The error for what stands at `pos` where an event should begin, with a hint where the
    /// mistake is a familiar one (an unquoted object name, Heckbert spellings).
    fn not_an_event(&self, pos: usize) -> PatternError {
        let expected = "an event (C, L, O, B, D, G, S, s, R, T, '.', '<', '[', a 'label' or '(')";
        let b = self.c.s.as_bytes();
        match b.get(pos).copied() {
            Some(b'"') => {
                let w = self.c.quoted_at(pos).unwrap_or_default();
                PatternError::hint(
                    pos,
                    &format!("\"{w}\""),
                    format!("labels in LPEs are written in single quotes: '{w}'"),
                )
            }
            Some(b'_') => {
                let name: String = b[pos + 1..]
                    .iter()
                    .take_while(|c| is_name_char(**c))
                    .map(|&c| c as char)
                    .collect();
                let event = match self.c.previous(pos) {
                    Some(c @ (b'D' | b'G' | b'S')) => format!("<. {} '{name}'>", c as char),
                    Some(c @ (b'R' | b'T')) => format!("<{} . '{name}'>", c as char),
                    Some(c @ (b'L' | b'C' | b'O' | b'B')) => format!("<{} '{name}'>", c as char),
                    _ => format!("'{name}'"),
                };
                PatternError::hint(
                    pos,
                    &format!("_{name}"),
                    format!("objects in LPEs are labels in single quotes: {event}"),
                )
            }
            Some(b'^') => {
                let event = match (self.c.previous(pos), b.get(pos + 1)) {
                    (Some(k @ (b'D' | b'G' | b'S')), Some(e @ (b'R' | b'T'))) => {
                        format!(": <{} {}>", *e as char, k as char)
                    }
                    _ => String::new(),
                };
                PatternError::hint(
                    pos,
                    "'^'",
                    format!("events in LPEs are written in angle brackets{event}"),
                )
            }
            Some(c) if c.is_ascii_alphanumeric() => {
                let (start, word) = self.c.word_around(pos);
                let hint = match word {
                    "E" => "LPEs write the camera as C (E is the eye of Heckbert patterns)".into(),
                    "X" => {
                        "LPEs write any scattering event as [DGS] (X is Heckbert notation)".into()
                    }
                    w => format!("object names in LPEs are written in single quotes: '{w}'"),
                };
                PatternError::hint(start, word, hint)
            }
            _ => PatternError::syntax(self.c.s, pos, expected),
        }
    }

    /// The error for an event in angle brackets, opened at `open`, that does not close at the
    /// cursor.
    fn unclosed_event(&self, open: usize) -> PatternError {
        let pos = self.c.pos;
        let b = self.c.s.as_bytes();
        match b.get(pos).copied() {
            Some(c) if c.is_ascii_alphanumeric() && !is_event_letter(&self.c.s[pos..]) => {
                let word: String = b[pos..]
                    .iter()
                    .take_while(|c| is_name_char(**c))
                    .map(|&c| c as char)
                    .collect();
                PatternError::hint(
                    pos,
                    &word,
                    format!("object names in LPEs are written in single quotes: '{word}'"),
                )
            }
            Some(b'"') => {
                let w = self.c.quoted_at(pos).unwrap_or_default();
                PatternError::hint(
                    pos,
                    &format!("\"{w}\""),
                    format!("labels in LPEs are written in single quotes: '{w}'"),
                )
            }
            Some(c @ (b'*' | b'+' | b'?' | b'{')) => {
                let body = self.c.s[open..pos].trim_end();
                let op = if c == b'{' {
                    let rest = &self.c.s[pos..];
                    &rest[..rest.find('}').map_or(rest.len(), |i| i + 1)]
                } else {
                    &self.c.s[pos..pos + 1]
                };
                PatternError::hint(
                    pos,
                    &format!("'{}'", c as char),
                    format!("repetitions go after the event's closing '>': {body}>{op}"),
                )
            }
            _ => self.c.err("'>' closing the event, or another 'label'"),
        }
    }

    /// `[...]` or `[^...]` of letters from `allowed`, at the '['; returns them and the negation.
    fn letter_set(&mut self, allowed: &[u8]) -> Result<(Vec<u8>, bool), PatternError> {
        self.c.pos += 1;
        let negated = self.c.peek() == Some(b'^');
        if negated {
            self.c.pos += 1;
        }
        let mut letters = vec![];
        while let Some(c) = self.c.peek().filter(|c| allowed.contains(c)) {
            letters.push(c);
            self.c.pos += 1;
        }
        if self.c.peek() != Some(b']') || letters.is_empty() {
            let what: Vec<String> = allowed.iter().map(|c| (*c as char).to_string()).collect();
            return Err(self.c.err(&format!("{} or ']'", what.join(", "))));
        }
        self.c.pos += 1;
        Ok((letters, negated))
    }

    /// Inside `<...>`: event type, then scattering, then labels.
    fn event_body(&mut self) -> Result<VertexPred, PatternError> {
        self.c.skip_ws();
        let type_consumed = matches!(self.c.peek(), Some(b'[' | b'L' | b'C' | b'O' | b'B'));
        let mut v = match self.c.peek() {
            Some(b'[') => {
                // A set of event types: [RT] (any), [^R] = T, ...
                let (letters, negated) = self.letter_set(b"RT")?;
                let has = |c: u8| letters.contains(&c) != negated;
                let event = match (has(b'R'), has(b'T')) {
                    (true, true) => None,
                    (true, false) => Some(Event::R),
                    (false, true) => Some(Event::T),
                    (false, false) => return Err(self.c.err("a type set that leaves R or T")),
                };
                VertexPred {
                    event,
                    ..VertexPred::kinds(KindSet::X)
                }
            }
            Some(b'R') => VertexPred {
                event: Some(Event::R),
                ..VertexPred::kinds(KindSet::X)
            },
            Some(b'T') => VertexPred {
                event: Some(Event::T),
                ..VertexPred::kinds(KindSet::X)
            },
            Some(b'L' | b'C' | b'O' | b'B') => self.single_event()?,
            Some(b'.') => VertexPred::kinds(KindSet::ANY),
            Some(c @ (b'D' | b'G' | b'S' | b's')) => {
                return Err(PatternError::hint(
                    self.c.pos,
                    &(c as char).to_string(),
                    format!(
                        "an event in angle brackets starts with its type, R, T or '.': <. {}>",
                        c as char
                    ),
                ));
            }
            Some(b'\'') => {
                let label = self.c.quoted_at(self.c.pos).unwrap_or_default();
                return Err(PatternError::hint(
                    self.c.pos,
                    &format!("'{label}'"),
                    format!(
                        "an event in angle brackets starts with its type and scattering: <. . '{label}'>, or write the label alone: '{label}'"
                    ),
                ));
            }
            _ => return Err(self.c.err("an event type (R, T, L, C, O, B or '.')")),
        };
        // R, T and '.' were only peeked at; sets and C/L/O/B consumed themselves.
        if !type_consumed {
            self.c.pos += 1;
        }
        self.c.skip_ws();
        let scattering = match self.c.peek() {
            Some(b'[') => {
                let (letters, negated) = self.letter_set(b"DGS")?;
                let mut set = 0;
                for (c, k) in [(b'D', Kind::D), (b'G', Kind::G), (b'S', Kind::S)] {
                    if letters.contains(&c) != negated {
                        set |= KindSet::of(k).0;
                    }
                }
                // letter_set consumed the ']'; step back so the common advance below lands after it.
                self.c.pos -= 1;
                Some(KindSet(set))
            }
            Some(b'D') => Some(KindSet::of(Kind::D)),
            Some(b'G') => Some(KindSet::of(Kind::G)),
            Some(b'S') => Some(KindSet::of(Kind::S)),
            Some(b's') => Some(NOTHING),
            Some(b'.') => Some(KindSet::ANY),
            _ => None,
        };
        if let Some(k) = scattering {
            self.c.pos += 1;
            v.kinds = KindSet(v.kinds.0 & k.0);
        }
        loop {
            self.c.skip_ws();
            match self.c.peek() {
                Some(b'\'') => {
                    let o = self.label()?;
                    v.object = Some(match v.object.take() {
                        None => o,
                        // Several labels must all hold: one object can only be one of them.
                        Some(prev) if prev.ids == o.ids => prev,
                        Some(_) => ObjectSet {
                            ids: vec![],
                            negated: false,
                        },
                    });
                }
                Some(b'.') => self.c.pos += 1,
                _ => return Ok(v),
            }
        }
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
            vec![],
        )
    }

    fn err(s: &str) -> String {
        parse_lpe(s, &names()).unwrap_err().to_string()
    }

    #[test]
    fn errors_say_that_labels_are_quoted() {
        // The tracker's case: an unquoted name inside an event read as "expected '>'".
        assert_eq!(
            err("C <R D floor> L"),
            "object names in LPEs are written in single quotes: 'floor' (column 8, found floor)"
        );
        assert_eq!(
            err("C <R floor> L"),
            "object names in LPEs are written in single quotes: 'floor' (column 6, found floor)"
        );
        // As an event of its own; the column is the name's start even when it begins with
        // an event letter.
        assert_eq!(
            err("C D S+ key"),
            "object names in LPEs are written in single quotes: 'key' (column 8, found key)"
        );
        assert_eq!(
            err("C D Lamp"),
            "object names in LPEs are written in single quotes: 'Lamp' (column 5, found Lamp)"
        );
        assert_eq!(
            err("C <R D \"floor\"> L"),
            "labels in LPEs are written in single quotes: 'floor' (column 8, found \"floor\")"
        );
    }

    #[test]
    fn errors_translate_heckbert_spellings() {
        assert_eq!(
            err("C D_floor L"),
            "objects in LPEs are labels in single quotes: <. D 'floor'> (column 4, found _floor)"
        );
        assert_eq!(
            err("C D^R L"),
            "events in LPEs are written in angle brackets: <R D> (column 4, found '^')"
        );
        assert_eq!(
            err("C D E"),
            "LPEs write the camera as C (E is the eye of Heckbert patterns) (column 5, found E)"
        );
        assert_eq!(
            err("C X+ L"),
            "LPEs write any scattering event as [DGS] (X is Heckbert notation) (column 3, found X)"
        );
    }

    #[test]
    fn errors_inside_angle_brackets() {
        assert_eq!(
            err("C <D> L"),
            "an event in angle brackets starts with its type, R, T or '.': <. D> (column 4, found D)"
        );
        assert_eq!(
            err("C <R D+> L"),
            "repetitions go after the event's closing '>': <R D>+ (column 7, found '+')"
        );
        assert_eq!(
            err("C <T S{2}> L"),
            "repetitions go after the event's closing '>': <T S>{2} (column 7, found '{')"
        );
        // A forgotten '>' before the next event is not mistaken for a name.
        assert_eq!(
            err("C <R D 'floor' L"),
            "expected '>' closing the event, or another 'label' at column 16, found 'L'"
        );
        assert_eq!(
            err("C 'floor L"),
            "expected the ' closing the label at column 11, found the end of the expression"
        );
        assert_eq!(
            err("C <R D 'flor'> L"),
            "unknown object 'flor' at column 9 (did you mean 'floor'?)"
        );
    }
}
