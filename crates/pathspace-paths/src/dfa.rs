//! Subset construction (as OSL's NFA → DFA stage) over *token classes*: tokens that satisfy the
//! same set of vertex predicates behave the same, and a token's class is found with two table
//! lookups (kind × event, and which referenced object it is, plus one bit per named region).
//! The DFA is built eagerly, within hard size limits, so that stepping is lock-free and
//! allocation-free from any number of threads.

use crate::error::PatternError;
use crate::nfa::Nfa;
use crate::token::{Event, Kind, NO_OBJECT, Token};
use std::collections::HashMap;

/// Most DFA states per direction.
pub const MAX_DFA_STATES: usize = 1 << 16;
/// Most transition-table entries per direction.
pub const MAX_TABLE: usize = 1 << 24;
/// Most distinct named regions in one pattern set.
pub const MAX_REGIONS: usize = 8;
/// Referenced object ids below this use a dense slot table.
const DENSE_OBJECTS: u32 = 1 << 16;
/// Most patterns in one set (status masks are `u64`).
pub const MAX_FILTERS: usize = 64;

type Bits = Vec<u64>;

fn set(b: &mut Bits, i: u32) {
    b[i as usize / 64] |= 1 << (i % 64);
}

fn has(b: &Bits, i: u32) -> bool {
    b[i as usize / 64] & (1 << (i % 64)) != 0
}

/// Per state, the union of `once` over the states reachable from it (itself included): a
/// worklist over the reversed transitions, each state revisited only when its set grows (at
/// most 64 times).
fn ever(next: &[u32], n_classes: usize, once: &[u64]) -> Vec<u64> {
    let n = once.len();
    let mut preds: Vec<Vec<u32>> = vec![vec![]; n];
    for (i, &t) in next.iter().enumerate() {
        let s = (i / n_classes) as u32;
        if preds[t as usize].last() != Some(&s) {
            preds[t as usize].push(s);
        }
    }
    let mut ever = once.to_vec();
    let mut work: Vec<u32> = (0..n as u32).collect();
    while let Some(t) = work.pop() {
        for &p in &preds[t as usize] {
            let m = ever[p as usize] | ever[t as usize];
            if m != ever[p as usize] {
                ever[p as usize] = m;
                work.push(p);
            }
        }
    }
    ever
}

/// A deterministic automaton for one reading direction of a pattern set.
#[derive(Clone, Debug)]
pub struct Dfa {
    next: Vec<u32>,
    n_classes: usize,
    class_table: Vec<u16>,
    objects: Vec<u32>,
    /// Object id → slot (0 = not referenced), dense while the referenced ids are small.
    slot_of: Vec<u16>,
    /// Whether `slot_of` covers every referenced id.
    dense: bool,
    regions: Vec<u32>,
    alive: Vec<u64>,
    accept: Vec<u64>,
    completed: Vec<u64>,
    /// Per state: the patterns some next token completes.
    may_complete: Vec<u64>,
    /// Per state: the patterns some later token completes.
    may_ever_complete: Vec<u64>,
    start: u32,
}

fn closure(nfa: &Nfa, seeds: impl IntoIterator<Item = u32>, words: usize) -> Bits {
    let mut b = vec![0u64; words];
    let mut stack: Vec<u32> = vec![];
    for s in seeds {
        if !has(&b, s) {
            set(&mut b, s);
            stack.push(s);
        }
    }
    while let Some(s) = stack.pop() {
        for &t in &nfa.states[s as usize].eps {
            if !has(&b, t) {
                set(&mut b, t);
                stack.push(t);
            }
        }
    }
    b
}

fn kind_event(ke: usize) -> (Kind, Event) {
    (Kind::ALL[ke / 3], [Event::None, Event::R, Event::T][ke % 3])
}

impl Dfa {
    /// Determinise `nfa`.
    pub fn build(nfa: &Nfa) -> Result<Self, PatternError> {
        let filters = nfa.starts.len();
        if filters > MAX_FILTERS {
            return Err(PatternError::TooComplex(format!(
                "more than {MAX_FILTERS} patterns in one set"
            )));
        }
        let mut objects: Vec<u32> = nfa
            .preds
            .iter()
            .flat_map(|p| p.object.iter().flat_map(|o| o.ids.iter().copied()))
            .collect();
        objects.sort_unstable();
        objects.dedup();
        let mut regions: Vec<u32> = nfa.preds.iter().filter_map(|p| p.region).collect();
        regions.sort_unstable();
        regions.dedup();
        if regions.len() > MAX_REGIONS {
            return Err(PatternError::TooComplex(format!(
                "more than {MAX_REGIONS} named regions"
            )));
        }
        // An object id no predicate names: all such objects behave alike.
        let other = (0..)
            .find(|i| objects.binary_search(i).is_err())
            .unwrap_or(NO_OBJECT);
        let n_slots = objects.len() + 1;
        let table_len = (15 * n_slots) << regions.len();
        if table_len > MAX_TABLE {
            return Err(PatternError::TooComplex(
                "too many distinct objects and regions".into(),
            ));
        }
        let pwords = nfa.preds.len().div_ceil(64).max(1);
        let mut class_of_mask: HashMap<Bits, u16> = HashMap::new();
        let mut class_masks: Vec<Bits> = vec![];
        let mut class_table = vec![0u16; table_len];
        for ke in 0..15 {
            let (k, e) = kind_event(ke);
            for slot in 0..n_slots {
                let obj = if slot == 0 { other } else { objects[slot - 1] };
                let t = Token::new(k, e, obj);
                for rmask in 0..(1usize << regions.len()) {
                    let mut m = vec![0u64; pwords];
                    for (i, p) in nfa.preds.iter().enumerate() {
                        let in_region = p
                            .region
                            .is_none_or(|r| rmask & (1 << regions.binary_search(&r).unwrap()) != 0);
                        if in_region && p.matches_token(t) {
                            set(&mut m, i as u32);
                        }
                    }
                    let next_id = class_masks.len() as u16;
                    let c = *class_of_mask.entry(m.clone()).or_insert_with(|| {
                        class_masks.push(m);
                        next_id
                    });
                    class_table[((ke * n_slots + slot) << regions.len()) | rmask] = c;
                }
            }
        }
        let n_classes = class_masks.len();
        let words = nfa.states.len().div_ceil(64).max(1);
        let mut index: HashMap<Bits, u32> = HashMap::new();
        let mut sets: Vec<Bits> = vec![];
        let dead = vec![0u64; words];
        index.insert(dead.clone(), 0);
        sets.push(dead);
        let start_set = closure(nfa, nfa.starts.iter().copied(), words);
        let start = *index.entry(start_set.clone()).or_insert_with(|| {
            sets.push(start_set);
            1
        });
        let mut next: Vec<u32> = vec![];
        let mut done = 0;
        while done < sets.len() {
            let cur = sets[done].clone();
            for mask in &class_masks {
                let targets = (0..nfa.states.len() as u32)
                    .filter(|&s| has(&cur, s))
                    .filter_map(|s| match nfa.states[s as usize].step {
                        Some((p, t)) if has(mask, p) => Some(t),
                        _ => None,
                    });
                let target = closure(nfa, targets, words);
                let id = match index.get(&target) {
                    Some(&id) => id,
                    None => {
                        if sets.len() >= MAX_DFA_STATES || (sets.len() + 1) * n_classes > MAX_TABLE
                        {
                            return Err(PatternError::TooComplex(format!(
                                "more than {MAX_DFA_STATES} automaton states"
                            )));
                        }
                        let id = sets.len() as u32;
                        index.insert(target.clone(), id);
                        sets.push(target);
                        id
                    }
                };
                next.push(id);
            }
            done += 1;
        }
        let mask_of = |pick: &dyn Fn(&Bits, usize) -> bool| -> Vec<u64> {
            sets.iter()
                .map(|s| {
                    (0..filters)
                        .filter(|&f| pick(s, f))
                        .fold(0u64, |m, f| m | 1 << f)
                })
                .collect()
        };
        let alive = mask_of(&|s, f| {
            (0..nfa.states.len()).any(|i| has(s, i as u32) && nfa.states[i].filter == f as u32)
        });
        let accept = mask_of(&|s, f| has(s, nfa.accepts[f]));
        let completed = mask_of(&|s, f| nfa.markers[f].iter().any(|&m| has(s, m)));
        let may_complete = (0..sets.len())
            .map(|s| {
                next[s * n_classes..(s + 1) * n_classes]
                    .iter()
                    .fold(0u64, |m, &t| m | completed[t as usize])
            })
            .collect::<Vec<u64>>();
        let may_ever_complete = ever(&next, n_classes, &may_complete);
        let mut slot_of = vec![];
        if let Some(&max) = objects.last().filter(|&&m| m < DENSE_OBJECTS) {
            slot_of = vec![0u16; max as usize + 1];
            for (i, &o) in objects.iter().enumerate() {
                slot_of[o as usize] = (i + 1) as u16;
            }
        }
        let dense = slot_of.len() == objects.last().map_or(0, |&m| m as usize + 1);
        Ok(Self {
            next,
            n_classes,
            class_table,
            objects,
            slot_of,
            dense,
            regions,
            alive,
            accept,
            completed,
            may_complete,
            may_ever_complete,
            start,
        })
    }

    /// Number of states (including the dead state).
    pub fn state_count(&self) -> usize {
        self.alive.len()
    }

    /// Number of token classes.
    pub fn class_count(&self) -> usize {
        self.n_classes
    }

    /// The start state.
    #[inline]
    pub fn start(&self) -> u32 {
        self.start
    }

    /// Region ids the patterns test.
    pub fn regions(&self) -> &[u32] {
        &self.regions
    }

    /// Consume one token; `in_region(id)` says whether the vertex lies in region `id`.
    #[inline]
    pub fn step(&self, state: u32, t: Token, in_region: &mut impl FnMut(u32) -> bool) -> u32 {
        self.step_bits(state, t, self.region_bits(in_region))
    }

    /// The regions that contain a vertex, one bit each in [`Dfa::regions`] order
    /// (`in_region(id)` answers for region `id`): computed once, a vertex's bits serve every
    /// token stepped there.
    #[inline]
    pub fn region_bits(&self, in_region: &mut impl FnMut(u32) -> bool) -> u32 {
        self.regions
            .iter()
            .enumerate()
            .fold(0, |b, (r, &id)| if in_region(id) { b | 1 << r } else { b })
    }

    /// Consume one token at a vertex whose regions are `bits` (from [`Dfa::region_bits`]).
    #[inline]
    pub fn step_bits(&self, state: u32, t: Token, bits: u32) -> u32 {
        let slot = if self.dense {
            self.slot_of.get(t.object() as usize).copied().unwrap_or(0) as usize
        } else {
            self.objects.binary_search(&t.object()).map_or(0, |i| i + 1)
        };
        let idx = ((t.kind_event() * (self.objects.len() + 1) + slot) << self.regions.len())
            | bits as usize;
        let c = self.class_table[idx] as usize;
        self.next[state as usize * self.n_classes + c]
    }

    /// Patterns that can still match.
    #[inline]
    pub fn alive(&self, state: u32) -> u64 {
        self.alive[state as usize]
    }

    /// Patterns that match the tokens read so far.
    #[inline]
    pub fn accepting(&self, state: u32) -> u64 {
        self.accept[state as usize]
    }

    /// Patterns whose own last vertex (before the implicit part) was just matched.
    #[inline]
    pub fn completed(&self, state: u32) -> u64 {
        self.completed[state as usize]
    }

    /// Patterns that some tokens read from here on would complete ([`Dfa::completed`] after
    /// one or more steps).
    #[inline]
    pub fn may_ever_complete(&self, state: u32) -> u64 {
        self.may_ever_complete[state as usize]
    }

    /// Patterns that some token read next would complete ([`Dfa::completed`] after one step).
    #[inline]
    pub fn may_complete(&self, state: u32) -> u64 {
        self.may_complete[state as usize]
    }
}
