//! The regular-expression skeleton both syntaxes share — alternation, sequence, repetition
//! (`* + ? {n} {n,} {n,m}`) and parenthesised groups — around a syntax-specific element.

use crate::ast::Node;
use crate::error::PatternError;
use crate::parse::is_name_char;

/// Deepest nesting of parentheses accepted (keeps recursion bounded on hostile input).
pub const MAX_NESTING: usize = 64;
/// Largest repetition count accepted.
pub const MAX_REPEAT: u32 = 64;

/// A position in the input.
pub struct Cursor<'a> {
    /// The input.
    pub s: &'a str,
    /// Byte offset.
    pub pos: usize,
    /// Current parenthesis depth.
    pub depth: usize,
}

impl<'a> Cursor<'a> {
    /// At the start of `s`.
    pub fn new(s: &'a str) -> Self {
        Self {
            s,
            pos: 0,
            depth: 0,
        }
    }

    /// The byte at the cursor.
    pub fn peek(&self) -> Option<u8> {
        self.s.as_bytes().get(self.pos).copied()
    }

    /// Skip whitespace.
    pub fn skip_ws(&mut self) {
        while self.peek().is_some_and(|c| c.is_ascii_whitespace()) {
            self.pos += 1;
        }
    }

    /// A syntax error at the cursor.
    pub fn err(&self, expected: &str) -> PatternError {
        PatternError::syntax(self.s, self.pos, expected)
    }

    /// The name-like word (letters, digits, `_`, `-`, `.`) that holds byte `pos`: its start
    /// and text.
    pub fn word_around(&self, pos: usize) -> (usize, &'a str) {
        let b = self.s.as_bytes();
        let mut start = pos;
        while start > 0 && is_name_char(b[start - 1]) {
            start -= 1;
        }
        let mut end = pos;
        while end < b.len() && is_name_char(b[end]) {
            end += 1;
        }
        (start, &self.s[start..end])
    }

    /// The text in quotes (single or double) that opens at byte `pos`, up to its closing
    /// quote or the end.
    pub fn quoted_at(&self, pos: usize) -> Option<&'a str> {
        let q = *self.s.as_bytes().get(pos)?;
        if q != b'\'' && q != b'"' {
            return None;
        }
        let rest = &self.s[pos + 1..];
        Some(&rest[..rest.find(q as char).unwrap_or(rest.len())])
    }

    /// The last character before byte `pos` that is not whitespace.
    pub fn previous(&self, pos: usize) -> Option<u8> {
        self.s.as_bytes()[..pos.min(self.s.len())]
            .iter()
            .rev()
            .copied()
            .find(|c| !c.is_ascii_whitespace())
    }

    fn number(&mut self) -> Result<u32, PatternError> {
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.pos += 1;
        }
        match self.s[start..self.pos].parse::<u32>() {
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

    /// A repetition suffix at the cursor, consumed: (min, max).
    fn repetition(&mut self) -> Result<Option<(u32, Option<u32>)>, PatternError> {
        let r = match self.peek() {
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
            _ => return Ok(None),
        };
        self.pos += 1;
        Ok(Some(r))
    }
}

/// A syntax: its cursor and how to read one element (anything but a parenthesised group).
pub trait Syntax<'a> {
    /// The cursor.
    fn cursor(&mut self) -> &mut Cursor<'a>;
    /// Read one element at the cursor.
    fn element(&mut self) -> Result<Node, PatternError>;
    /// What a sequence needs at least one of, for error messages.
    fn expected_element(&self) -> &'static str;
}

/// Parse a whole expression; `trailing` says what may follow an element, for errors.
pub fn parse_all<'a>(p: &mut impl Syntax<'a>, trailing: &str) -> Result<Node, PatternError> {
    p.cursor().skip_ws();
    let root = alt(p)?;
    let c = p.cursor();
    c.skip_ws();
    if c.pos < c.s.len() {
        return Err(c.err(trailing));
    }
    Ok(root)
}

fn alt<'a>(p: &mut impl Syntax<'a>) -> Result<Node, PatternError> {
    let mut alts = vec![seq(p)?];
    while p.cursor().peek() == Some(b'|') {
        p.cursor().pos += 1;
        p.cursor().skip_ws();
        alts.push(seq(p)?);
    }
    Ok(if alts.len() == 1 {
        alts.pop().unwrap()
    } else {
        Node::Alt(alts)
    })
}

fn seq<'a>(p: &mut impl Syntax<'a>) -> Result<Node, PatternError> {
    let mut items = vec![];
    while !matches!(p.cursor().peek(), None | Some(b'|') | Some(b')')) {
        items.push(rep(p)?);
        p.cursor().skip_ws();
    }
    match items.len() {
        0 => {
            let expected = p.expected_element();
            Err(p.cursor().err(expected))
        }
        1 => Ok(items.pop().unwrap()),
        _ => Ok(Node::Seq(items)),
    }
}

fn rep<'a>(p: &mut impl Syntax<'a>) -> Result<Node, PatternError> {
    let mut node = atom(p)?;
    loop {
        p.cursor().skip_ws();
        let Some((min, max)) = p.cursor().repetition()? else {
            return Ok(node);
        };
        node = Node::Repeat {
            node: Box::new(node),
            min,
            max,
        };
    }
}

fn atom<'a>(p: &mut impl Syntax<'a>) -> Result<Node, PatternError> {
    if p.cursor().peek() != Some(b'(') {
        return p.element();
    }
    let c = p.cursor();
    if c.depth >= MAX_NESTING {
        return Err(c.err(&format!("at most {MAX_NESTING} nested parentheses")));
    }
    c.depth += 1;
    c.pos += 1;
    c.skip_ws();
    let inner = alt(p)?;
    let c = p.cursor();
    c.skip_ws();
    if c.peek() != Some(b')') {
        return Err(c.err("')'"));
    }
    c.pos += 1;
    c.depth -= 1;
    Ok(inner)
}
