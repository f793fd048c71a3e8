//! Thompson construction (Thompson 1968; as OSL's `lpexp` → NFA stage): a pattern becomes an
//! automaton whose transitions test one vertex predicate. Anchoring is applied here
//! ([`crate::anchor`]): a match that does not begin with `L` gets `L X*` in front, one that
//! does not end with `E` gets `X* E` behind. A *marker* state sits where the user's pattern
//! ends and the implicit part begins: reaching it means the user's last vertex has just been
//! matched.

use crate::anchor::anchored;
use crate::ast::{KindSet, Node, Pattern, VertexPred};
use crate::error::PatternError;
use crate::token::Kind;
use std::collections::HashMap;

/// Most NFA states per pattern set.
pub const MAX_NFA_STATES: usize = 4096;

/// One NFA state: an optional predicate transition and ε-edges.
#[derive(Clone, Debug, Default)]
pub struct NState {
    /// (predicate index, target) of the vertex transition.
    pub step: Option<(u32, u32)>,
    /// ε-transitions.
    pub eps: Vec<u32>,
    /// Which pattern of the set the state belongs to.
    pub filter: u32,
}

/// Reading direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// From the light end towards the eye (photons, light sub-paths).
    FromLight,
    /// From the eye end towards the light (importons, eye sub-paths).
    FromEye,
}

/// An NFA over interned predicates, for a set of patterns.
#[derive(Clone, Debug, Default)]
pub struct Nfa {
    /// States.
    pub states: Vec<NState>,
    /// Start state per pattern.
    pub starts: Vec<u32>,
    /// Accepting state per pattern.
    pub accepts: Vec<u32>,
    /// Marker states per pattern (end of the user's pattern in each alternative).
    pub markers: Vec<Vec<u32>>,
    /// Interned predicates.
    pub preds: Vec<VertexPred>,
    pred_index: HashMap<VertexPred, u32>,
}

impl Nfa {
    /// Build the automaton of `patterns` read in direction `dir`.
    pub fn build(patterns: &[Pattern], dir: Direction) -> Result<Self, PatternError> {
        let mut nfa = Nfa::default();
        for (f, p) in patterns.iter().enumerate() {
            nfa.add_pattern(p, dir, f as u32)?;
        }
        Ok(nfa)
    }

    fn new_state(&mut self, filter: u32) -> Result<u32, PatternError> {
        if self.states.len() >= MAX_NFA_STATES {
            return Err(PatternError::TooComplex(format!(
                "more than {MAX_NFA_STATES} automaton states"
            )));
        }
        self.states.push(NState {
            filter,
            ..Default::default()
        });
        Ok((self.states.len() - 1) as u32)
    }

    fn pred(&mut self, v: &VertexPred) -> u32 {
        if let Some(&i) = self.pred_index.get(v) {
            return i;
        }
        let i = self.preds.len() as u32;
        self.preds.push(v.clone());
        self.pred_index.insert(v.clone(), i);
        i
    }

    fn add_pattern(&mut self, p: &Pattern, dir: Direction, f: u32) -> Result<(), PatternError> {
        let start = self.new_state(f)?;
        let accept = self.new_state(f)?;
        let mut markers = vec![];
        let lights = Node::Vertex(VertexPred::kinds(KindSet::of(Kind::L)));
        let eye = Node::Vertex(VertexPred::kinds(KindSet::of(Kind::E)));
        let any = Node::Repeat {
            node: Box::new(Node::Vertex(VertexPred::kinds(KindSet::X))),
            min: 0,
            max: None,
        };
        for alt in p.root.alternatives() {
            for a in anchored(alt) {
                // In reading order: the implicit part before the user's pattern, the pattern,
                // then the implicit part after it, where the marker goes.
                let (before, body, after) = match dir {
                    Direction::FromLight => (
                        a.head.then(|| Node::Seq(vec![lights.clone(), any.clone()])),
                        a.body,
                        a.tail.then(|| Node::Seq(vec![any.clone(), eye.clone()])),
                    ),
                    Direction::FromEye => (
                        a.tail.then(|| Node::Seq(vec![eye.clone(), any.clone()])),
                        a.body.reversed(),
                        a.head.then(|| Node::Seq(vec![any.clone(), lights.clone()])),
                    ),
                };
                let mut cur = start;
                if let Some(b) = before {
                    let (s, e) = self.fragment(&b, f)?;
                    self.states[cur as usize].eps.push(s);
                    cur = e;
                }
                let (s, e) = self.fragment(&body, f)?;
                self.states[cur as usize].eps.push(s);
                let marker = self.new_state(f)?;
                self.states[e as usize].eps.push(marker);
                markers.push(marker);
                cur = marker;
                if let Some(a) = after {
                    let (s, e) = self.fragment(&a, f)?;
                    self.states[cur as usize].eps.push(s);
                    cur = e;
                }
                self.states[cur as usize].eps.push(accept);
            }
        }
        self.starts.push(start);
        self.accepts.push(accept);
        self.markers.push(markers);
        Ok(())
    }

    /// Thompson fragment of a node: (entry, exit).
    fn fragment(&mut self, n: &Node, f: u32) -> Result<(u32, u32), PatternError> {
        match n {
            Node::Vertex(v) => {
                let (s, e) = (self.new_state(f)?, self.new_state(f)?);
                let p = self.pred(v);
                self.states[s as usize].step = Some((p, e));
                Ok((s, e))
            }
            Node::Seq(items) if items.is_empty() => {
                // The empty sequence (anchoring makes it for optional parts).
                let s = self.new_state(f)?;
                Ok((s, s))
            }
            Node::Seq(items) => {
                let (s, mut e) = self.fragment(&items[0], f)?;
                for it in &items[1..] {
                    let (s2, e2) = self.fragment(it, f)?;
                    self.states[e as usize].eps.push(s2);
                    e = e2;
                }
                Ok((s, e))
            }
            Node::Alt(items) => {
                let (s, e) = (self.new_state(f)?, self.new_state(f)?);
                for it in items {
                    let (s2, e2) = self.fragment(it, f)?;
                    self.states[s as usize].eps.push(s2);
                    self.states[e2 as usize].eps.push(e);
                }
                Ok((s, e))
            }
            Node::Repeat { node, min, max } => {
                let s = self.new_state(f)?;
                let mut e = s;
                for _ in 0..*min {
                    let (s2, e2) = self.fragment(node, f)?;
                    self.states[e as usize].eps.push(s2);
                    e = e2;
                }
                match max {
                    None => {
                        // Kleene star on one more copy.
                        let (s2, e2) = self.fragment(node, f)?;
                        let out = self.new_state(f)?;
                        self.states[e as usize].eps.extend([s2, out]);
                        self.states[e2 as usize].eps.extend([s2, out]);
                        e = out;
                    }
                    Some(m) => {
                        let out = self.new_state(f)?;
                        for _ in *min..*m {
                            let (s2, e2) = self.fragment(node, f)?;
                            self.states[e as usize].eps.extend([s2, out]);
                            e = e2;
                        }
                        self.states[e as usize].eps.push(out);
                        e = out;
                    }
                }
                Ok((s, e))
            }
        }
    }
}
