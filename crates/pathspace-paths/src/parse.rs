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
use crate::names::Names;
use crate::token::{Event, Kind};

/// Deepest nesting of parentheses accepted (keeps recursion bounded on hostile input).
const MAX_NESTING: usize = 64;
/// Largest repetition count accepted.
pub const MAX_REPEAT: u32 = 64;

/// Parse a pattern in Heckbert notation.
pub fn parse(input: &str, names: &Names) -> Result<Pattern, PatternError> {
    let mut p = Parser {
        s: input,
        pos: 0,
        names,
        depth: 0,
    };
    p.skip_ws();
    let root = p.alt()?;
    p.skip_ws();
    if p.pos < input.len() {
        return Err(PatternError::syntax(
            input,
            p.pos,
            "a vertex, '|', ')' or a repetition",
        ));
    }
    Ok(Pattern { root })
}

/// Characters of a bare object or region name.
pub(crate) fn is_name_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'-' | b'.')
}

struct Parser<'a> {
    s: &'a str,
    pos: usize,
    names: &'a Names,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.as_bytes().get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(|c| c.is_ascii_whitespace()) {
            self.pos += 1;
        }
    }

    fn err(&self, expected: &str) -> PatternError {
        PatternError::syntax(self.s, self.pos, expected)
    }

    fn alt(&mut self) -> Result<Node, PatternError> {
        let mut alts = vec![self.seq()?];
        while self.peek() == Some(b'|') {
            self.pos += 1;
            self.skip_ws();
            alts.push(self.seq()?);
        }
        Ok(if alts.len() == 1 {
            alts.pop().unwrap()
        } else {
            Node::Alt(alts)
        })
    }

    fn at_seq_end(&self) -> bool {
        matches!(self.peek(), None | Some(b'|') | Some(b')'))
    }

    fn seq(&mut self) -> Result<Node, PatternError> {
        let mut items = vec![];
        while !self.at_seq_end() {
            items.push(self.rep()?);
            self.skip_ws();
        }
        match items.len() {
            0 => Err(self.err("a vertex kind (L, E, D, G, S, X), '[' or '('")),
            1 => Ok(items.pop().unwrap()),
            _ => Ok(Node::Seq(items)),
        }
    }

    fn number(&mut self) -> Result<u32, PatternError> {
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.pos += 1;
        }
        let text = &self.s[start..self.pos];
        match text.parse::<u32>() {
            Ok(n) if n <= MAX_REPEAT => Ok(n),
            Ok(_) => {
                self.pos = start;
                Err(self.err(&format!("a repetition count of at most {MAX_REPEAT}")))
            }
            Err(_) => {
                self.pos = start;
                Err(self.err("a number"))
            }
        }
    }

    fn rep(&mut self) -> Result<Node, PatternError> {
        let mut node = self.atom()?;
        loop {
            self.skip_ws();
            let (min, max) = match self.peek() {
                Some(b'*') => (0, None),
                Some(b'+') => (1, None),
                Some(b'?') => (0, Some(1)),
                Some(b'{') => {
                    self.pos += 1;
                    self.skip_ws();
                    let n = self.number()?;
                    self.skip_ws();
                    let max = if self.peek() == Some(b',') {
                        self.pos += 1;
                        self.skip_ws();
                        if self.peek() == Some(b'}') {
                            None
                        } else {
                            Some(self.number()?)
                        }
                    } else {
                        Some(n)
                    };
                    self.skip_ws();
                    if self.peek() != Some(b'}') {
                        return Err(self.err("'}' closing the repetition"));
                    }
                    if max.is_some_and(|m| m < n) {
                        return Err(self.err("a maximum not below the minimum"));
                    }
                    (n, max)
                }
                _ => return Ok(node),
            };
            self.pos += 1;
            node = Node::Repeat {
                node: Box::new(node),
                min,
                max,
            };
        }
    }

    fn atom(&mut self) -> Result<Node, PatternError> {
        if self.peek() == Some(b'(') {
            if self.depth >= MAX_NESTING {
                return Err(self.err(&format!("at most {MAX_NESTING} nested parentheses")));
            }
            self.depth += 1;
            self.pos += 1;
            self.skip_ws();
            let inner = self.alt()?;
            self.skip_ws();
            if self.peek() != Some(b')') {
                return Err(self.err("')'"));
            }
            self.pos += 1;
            self.depth -= 1;
            return Ok(inner);
        }
        self.vertex().map(Node::Vertex)
    }

    fn vertex(&mut self) -> Result<VertexPred, PatternError> {
        let kinds = match self.peek() {
            Some(b'L') => KindSet::of(Kind::L),
            Some(b'E') => KindSet::of(Kind::E),
            Some(b'D') => KindSet::of(Kind::D),
            Some(b'G') => KindSet::of(Kind::G),
            Some(b'S') => KindSet::of(Kind::S),
            Some(b'X') => KindSet::X,
            Some(b'[') => {
                self.pos += 1;
                let negated = self.peek() == Some(b'^');
                if negated {
                    self.pos += 1;
                }
                let mut set = 0u8;
                loop {
                    match self.peek() {
                        Some(b'D') => set |= KindSet::of(Kind::D).0,
                        Some(b'G') => set |= KindSet::of(Kind::G).0,
                        Some(b'S') => set |= KindSet::of(Kind::S).0,
                        Some(b']') if set != 0 => break,
                        _ => {
                            return Err(self.err(if set == 0 {
                                "D, G or S in the class"
                            } else {
                                "D, G, S or ']'"
                            }));
                        }
                    }
                    self.pos += 1;
                }
                let set = if negated { KindSet::X.0 & !set } else { set };
                if set == 0 {
                    return Err(self.err("a class that leaves some kind (D, G, S)"));
                }
                KindSet(set)
            }
            _ => return Err(self.err("a vertex kind (L, E, D, G, S, X)")),
        };
        self.pos += 1;
        let mut v = VertexPred::kinds(kinds);
        if self.peek() == Some(b'^') {
            self.pos += 1;
            v.event = Some(match self.peek() {
                Some(b'R') => Event::R,
                Some(b'T') => Event::T,
                _ => return Err(self.err("R or T after '^'")),
            });
            self.pos += 1;
        }
        if self.peek() == Some(b'_') {
            self.pos += 1;
            v.object = Some(self.object()?);
        }
        if self.peek() == Some(b'@') {
            self.pos += 1;
            let start = self.pos;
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

    fn bare_name(&mut self, expected: &str) -> Result<String, PatternError> {
        let start = self.pos;
        while self.peek().is_some_and(is_name_char) {
            self.pos += 1;
        }
        if self.pos == start {
            return Err(self.err(expected));
        }
        Ok(self.s[start..self.pos].to_string())
    }

    fn object(&mut self) -> Result<ObjectSet, PatternError> {
        if self.peek() == Some(b'!') {
            self.pos += 1;
            let mut inner = self.object()?;
            inner.negated = !inner.negated;
            return Ok(inner);
        }
        let start = self.pos;
        let name = if self.peek() == Some(b'{') {
            self.pos += 1;
            let begin = self.pos;
            while self.peek().is_some_and(|c| c != b'}') {
                self.pos += 1;
            }
            if self.peek() != Some(b'}') {
                return Err(self.err("'}' closing the object name"));
            }
            let name = self.s[begin..self.pos].to_string();
            self.pos += 1;
            if name.is_empty() {
                return Err(PatternError::syntax(
                    self.s,
                    begin,
                    "an object name inside '{}'",
                ));
            }
            name
        } else {
            self.bare_name("an object name or id after '_'")?
        };
        let id = self
            .names
            .object(&name)
            .ok_or_else(|| PatternError::UnknownName {
                column: start + 1,
                what: "object",
                suggestions: self.names.suggest(&name),
                name,
            })?;
        Ok(ObjectSet {
            ids: vec![id],
            negated: false,
        })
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
