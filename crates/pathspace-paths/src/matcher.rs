//! Compiled pattern sets: both reading directions of up to 64 patterns, stepping together one
//! vertex at a time, and reporting per pattern *matched*, *cannot match* or *undecided*, and
//! whether the pattern's last vertex has just been matched (the vertex a retarget edit moves).

use crate::ast::Pattern;
use crate::dfa::Dfa;
use crate::error::PatternError;
pub use crate::nfa::Direction;
use crate::nfa::Nfa;
use crate::token::Token;

/// Outcome for one pattern after some steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The tokens read so far form a complete match.
    Matched,
    /// No continuation can match.
    CannotMatch,
    /// Some continuation may match.
    Undecided,
}

/// Where a path is in the automaton: `Copy`, four bytes, carried per photon.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MatchState(u32);

/// The named regions that contain one vertex, as one direction's automaton numbers them:
/// found once per vertex, they serve every token stepped there. The default is none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RegionBits(u32);

/// Several patterns compiled to step together, in both directions.
#[derive(Clone, Debug)]
pub struct FilterSet {
    from_light: Dfa,
    from_eye: Dfa,
    len: usize,
}

impl FilterSet {
    /// Compile patterns (at most 64).
    pub fn compile(patterns: &[Pattern]) -> Result<Self, PatternError> {
        Ok(Self {
            from_light: Dfa::build(&Nfa::build(patterns, Direction::FromLight)?)?,
            from_eye: Dfa::build(&Nfa::build(patterns, Direction::FromEye)?)?,
            len: patterns.len(),
        })
    }

    /// Number of patterns.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the set holds no pattern.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The automaton of one direction.
    pub fn dfa(&self, dir: Direction) -> &Dfa {
        match dir {
            Direction::FromLight => &self.from_light,
            Direction::FromEye => &self.from_eye,
        }
    }

    /// Automaton size (states of both directions).
    pub fn state_count(&self) -> usize {
        self.from_light.state_count() + self.from_eye.state_count()
    }

    /// State before any vertex.
    #[inline]
    pub fn start(&self, dir: Direction) -> MatchState {
        MatchState(self.dfa(dir).start())
    }

    /// Consume a vertex that lies in no named region.
    #[inline]
    pub fn step(&self, dir: Direction, s: MatchState, t: Token) -> MatchState {
        MatchState(self.dfa(dir).step(s.0, t, &mut |_| false))
    }

    /// Consume a vertex; `in_region(region id)` answers the region tests for its position.
    #[inline]
    pub fn step_with(
        &self,
        dir: Direction,
        s: MatchState,
        t: Token,
        mut in_region: impl FnMut(u32) -> bool,
    ) -> MatchState {
        MatchState(self.dfa(dir).step(s.0, t, &mut in_region))
    }

    /// Consume a vertex at `position`, testing regions with `region_test(region id, position)`.
    #[inline]
    pub fn step_at(
        &self,
        dir: Direction,
        s: MatchState,
        t: Token,
        position: [f32; 3],
        region_test: &impl Fn(u32, [f32; 3]) -> bool,
    ) -> MatchState {
        self.step_with(dir, s, t, |r| region_test(r, position))
    }

    /// The regions that contain a vertex at `position` for direction `dir`'s automaton.
    #[inline]
    pub fn regions_at(
        &self,
        dir: Direction,
        position: [f32; 3],
        region_test: &impl Fn(u32, [f32; 3]) -> bool,
    ) -> RegionBits {
        RegionBits(self.dfa(dir).region_bits(&mut |r| region_test(r, position)))
    }

    /// Consume a vertex that lies in the regions `regions` (from [`FilterSet::regions_at`] with
    /// the same direction).
    #[inline]
    pub fn step_in(
        &self,
        dir: Direction,
        s: MatchState,
        t: Token,
        regions: RegionBits,
    ) -> MatchState {
        MatchState(self.dfa(dir).step_bits(s.0, t, regions.0))
    }

    /// Status of pattern `i`.
    #[inline]
    pub fn status(&self, dir: Direction, s: MatchState, i: usize) -> Status {
        let d = self.dfa(dir);
        if d.accepting(s.0) >> i & 1 == 1 {
            Status::Matched
        } else if d.alive(s.0) >> i & 1 == 0 {
            Status::CannotMatch
        } else {
            Status::Undecided
        }
    }

    /// Bit `i` set: pattern `i` matched the tokens so far.
    #[inline]
    pub fn matched(&self, dir: Direction, s: MatchState) -> u64 {
        self.dfa(dir).accepting(s.0)
    }

    /// Bit `i` set: pattern `i` can still match.
    #[inline]
    pub fn alive(&self, dir: Direction, s: MatchState) -> u64 {
        self.dfa(dir).alive(s.0)
    }

    /// Bit `i` set: pattern `i`'s last vertex was matched by the token just consumed.
    #[inline]
    pub fn completed(&self, dir: Direction, s: MatchState) -> u64 {
        self.dfa(dir).completed(s.0)
    }

    /// Bit `i` set: some vertex read next would complete pattern `i`'s last vertex (a cheap
    /// test before building the vertex's tokens).
    #[inline]
    pub fn may_complete(&self, dir: Direction, s: MatchState) -> u64 {
        self.dfa(dir).may_complete(s.0)
    }

    /// Bit `i` set: some vertices read from here on would complete pattern `i`'s last vertex
    /// (clear for every pattern: the state no longer matters to edits that move vertices).
    #[inline]
    pub fn may_ever_complete(&self, dir: Direction, s: MatchState) -> u64 {
        self.dfa(dir).may_ever_complete(s.0)
    }

    /// Whether the whole path (light first) matches pattern `i`.
    pub fn matches(&self, path: &[Token], i: usize) -> bool {
        let s = path.iter().fold(self.start(Direction::FromLight), |s, &t| {
            self.step(Direction::FromLight, s, t)
        });
        self.status(Direction::FromLight, s, i) == Status::Matched
    }
}
