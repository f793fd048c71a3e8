//! Vertex tokens: one per path vertex — its kind (L, E, D, G, S), event (R, T) and object id —
//! packed in a `u32`, and an inline, allocation-free path prefix that integrators carry.

use std::fmt;

/// Vertex kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Kind {
    /// A light (the path's first vertex).
    L = 0,
    /// The eye (the path's last vertex).
    E = 1,
    /// Diffuse scattering.
    D = 2,
    /// Glossy scattering.
    G = 3,
    /// Specular scattering.
    S = 4,
}

impl Kind {
    /// All kinds, in bit order.
    pub const ALL: [Kind; 5] = [Kind::L, Kind::E, Kind::D, Kind::G, Kind::S];

    /// The notation letter.
    pub fn letter(self) -> char {
        ['L', 'E', 'D', 'G', 'S'][self as usize]
    }
}

/// Scattering event: reflection or transmission (or none, for L and E).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Event {
    /// No scattering (lights and the eye).
    None = 0,
    /// Reflection (`^R`).
    R = 1,
    /// Transmission (`^T`).
    T = 2,
}

/// Object id recorded for the eye and for vertices without an object.
pub const NO_OBJECT: u32 = (1 << 27) - 1;

/// A path vertex: kind (3 bits), event (2 bits) and object id (27 bits).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Token(pub u32);

impl Token {
    /// Pack a vertex; object ids above 2²⁷ − 2 are clamped to [`NO_OBJECT`].
    #[inline]
    pub const fn new(kind: Kind, event: Event, object: u32) -> Self {
        let object = if object > NO_OBJECT {
            NO_OBJECT
        } else {
            object
        };
        Token(kind as u32 | (event as u32) << 3 | object << 5)
    }

    /// The kind.
    #[inline]
    pub fn kind(self) -> Kind {
        Kind::ALL[(self.0 & 7).min(4) as usize]
    }

    /// The event.
    #[inline]
    pub fn event(self) -> Event {
        match (self.0 >> 3) & 3 {
            1 => Event::R,
            2 => Event::T,
            _ => Event::None,
        }
    }

    /// The object id.
    #[inline]
    pub fn object(self) -> u32 {
        self.0 >> 5
    }

    /// Kind and event as one index in 0..15.
    #[inline]
    pub(crate) fn kind_event(self) -> usize {
        (self.0 & 7).min(4) as usize * 3 + ((self.0 >> 3) & 3).min(2) as usize
    }
}

impl fmt::Debug for Token {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.kind().letter())?;
        match self.event() {
            Event::R => write!(f, "^R")?,
            Event::T => write!(f, "^T")?,
            Event::None => {}
        }
        if self.object() != NO_OBJECT {
            write!(f, "_{}", self.object())?;
        }
        Ok(())
    }
}

/// Longest path prefix carried inline.
pub const MAX_PATH: usize = 32;

/// A path prefix of up to [`MAX_PATH`] tokens, light first, stored inline (`Copy`, no heap).
/// Equality and hashing look at the tokens in use only.
#[derive(Clone, Copy)]
pub struct PathPrefix {
    tokens: [Token; MAX_PATH],
    len: u8,
}

impl Default for PathPrefix {
    fn default() -> Self {
        Self {
            tokens: [Token(0); MAX_PATH],
            len: 0,
        }
    }
}

impl PathPrefix {
    /// An empty prefix.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append a token; returns false (and leaves the prefix unchanged) when full.
    #[inline]
    pub fn push(&mut self, t: Token) -> bool {
        if (self.len as usize) < MAX_PATH {
            self.tokens[self.len as usize] = t;
            self.len += 1;
            true
        } else {
            false
        }
    }

    /// Remove every token.
    #[inline]
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Replace the last token (no-op when empty): a vertex's token is known only once the
    /// path scatters there.
    #[inline]
    pub fn set_last(&mut self, t: Token) {
        if self.len > 0 {
            self.tokens[self.len as usize - 1] = t;
        }
    }

    /// The tokens.
    #[inline]
    pub fn as_slice(&self) -> &[Token] {
        &self.tokens[..self.len as usize]
    }

    /// Number of tokens.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl PartialEq for PathPrefix {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl Eq for PathPrefix {}

impl std::hash::Hash for PathPrefix {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.as_slice().hash(state);
    }
}

impl fmt::Debug for PathPrefix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_round_trip_their_fields() {
        for k in Kind::ALL {
            for e in [Event::None, Event::R, Event::T] {
                for o in [0, 1, 12345, NO_OBJECT] {
                    let t = Token::new(k, e, o);
                    assert_eq!((t.kind(), t.event(), t.object()), (k, e, o));
                }
            }
        }
        assert_eq!(Token::new(Kind::D, Event::R, u32::MAX).object(), NO_OBJECT);
    }

    #[test]
    fn prefix_is_bounded_and_inline() {
        let mut p = PathPrefix::new();
        for i in 0..MAX_PATH {
            assert!(p.push(Token::new(Kind::D, Event::R, i as u32)));
        }
        assert!(!p.push(Token::new(Kind::E, Event::None, NO_OBJECT)));
        assert_eq!(p.len(), MAX_PATH);
        assert!(std::mem::size_of::<PathPrefix>() <= 4 * MAX_PATH + 4);
        // Tokens left behind by a cleared prefix do not count.
        let mut a = p;
        a.clear();
        a.push(Token::new(Kind::L, Event::None, 1));
        let mut b = PathPrefix::new();
        b.push(Token::new(Kind::L, Event::None, 1));
        assert!(a == b);
        use std::hash::BuildHasher;
        let s = std::collections::hash_map::RandomState::new();
        assert_eq!(s.hash_one(a), s.hash_one(b));
    }
}
