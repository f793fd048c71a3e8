//! Per-class output layers: contributions are split by the class of the full path (light →
//! eye) that carried them, using compiled path expressions (`pathspace-paths`). Integrators
//! step the automaton as they create vertices — the path tracer from the eye, the light tracer
//! from the light — and add each contribution to every layer whose expression matches. Layers
//! whose expressions partition path space sum to the beauty image.

use crate::bsdf::Lobe;
use pathspace_math::{Rgb, Vec3};
use pathspace_paths::{
    Direction, Event, FilterSet, Kind, MatchState, NO_OBJECT, Pattern, PatternError, Token,
};
use pathspace_scene::{LobeKind, ObjectId};

/// Most layers one render can write.
pub const MAX_LAYERS: usize = 16;

/// Longest layer name in bytes: OpenEXR attribute and channel names hold at most 255 bytes
/// (with the long names of EXR 2), and the layer's expression attribute `pathspace/layer/NAME`
/// adds 16.
pub const MAX_LAYER_NAME: usize = 239;

/// Per-sample layer values.
pub type LayerValues = [Rgb; MAX_LAYERS];

/// Named layers and their compiled expressions.
#[derive(Clone, Debug)]
pub struct Layers {
    /// Layer names, in output order.
    pub names: Vec<String>,
    /// The expressions, compiled together.
    pub set: FilterSet,
    /// The expressions (so that more layers can be compiled with them).
    pub patterns: Vec<Pattern>,
    /// Expressions from this index on form a partition: their layers hold each combination
    /// of them a path matches (see [`Layers::partitioned`]).
    split: usize,
}

impl Layers {
    /// Whether `other` classifies paths into the same layers (same names, expressions and
    /// partition).
    pub fn same_classes(&self, other: &Self) -> bool {
        (&self.names, &self.patterns, self.split) == (&other.names, &other.patterns, other.split)
    }

    /// Compile named expressions into layers.
    pub fn new(names: Vec<String>, patterns: Vec<Pattern>) -> Result<Self, PatternError> {
        Ok(Self {
            set: FilterSet::compile(&patterns)?,
            split: patterns.len(),
            names,
            patterns,
        })
    }

    /// Layers `names` for `patterns`, then one layer per non-empty combination of the
    /// `partitioned` expressions: a path matching exactly the set c of them (bit i = the i-th)
    /// goes to layer `names.len() + c − 1`, so overlapping classes stay apart (what colour edits
    /// need to compose in stack order).
    pub fn partitioned(
        mut names: Vec<String>,
        mut patterns: Vec<Pattern>,
        partitioned: Vec<(String, Pattern)>,
    ) -> Result<Self, PatternError> {
        let split = patterns.len();
        let k = partitioned.len();
        if split + (1 << k) - 1 > MAX_LAYERS {
            return Err(PatternError::TooComplex(format!(
                "{split} layers and {k} colour edits need {} layers (at most {MAX_LAYERS})",
                split + (1 << k) - 1
            )));
        }
        for c in 1..1usize << k {
            let parts: Vec<&str> = (0..k)
                .filter(|i| c >> i & 1 == 1)
                .map(|i| partitioned[i].0.as_str())
                .collect();
            names.push(parts.join(" & "));
        }
        patterns.extend(partitioned.into_iter().map(|(_, p)| p));
        Ok(Self {
            set: FilterSet::compile(&patterns)?,
            names,
            patterns,
            split,
        })
    }

    /// Output layers (bit i = layer i) of a path whose expressions matched are `matched`.
    #[inline]
    pub fn slots(&self, matched: u64) -> u64 {
        if self.split >= 64 {
            return matched;
        }
        let own = matched & ((1u64 << self.split) - 1);
        match matched >> self.split {
            0 => own,
            c => own | 1 << (self.split as u64 + c - 1),
        }
    }

    /// Number of layers.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Add `value` to every layer that the path state `s` matches.
    #[inline]
    pub fn add(&self, dir: Direction, s: MatchState, value: Rgb, out: &mut LayerValues) {
        let mut m = self.slots(self.set.matched(dir, s));
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            if i < MAX_LAYERS {
                out[i] += value;
            }
        }
    }
}

/// Token of a scattering vertex: the lobe's kind, the event by the geometric normal (incoming
/// and outgoing directions on opposite sides = transmission), and the object.
#[inline]
pub fn scatter_token(lobe: Lobe, wo: Vec3, wi: Vec3, ng: Vec3, object: ObjectId) -> Token {
    let kind = match lobe.kind {
        LobeKind::Diffuse => Kind::D,
        LobeKind::Glossy => Kind::G,
        LobeKind::Specular => Kind::S,
    };
    let event = if wo.dot(ng) * wi.dot(ng) < 0.0 {
        Event::T
    } else {
        Event::R
    };
    Token::new(kind, event, object.0)
}

/// Token of a vertex scattered by `lobe` (its event as the lobe defines it), before the
/// directions are known: what retarget probes test.
#[inline]
pub fn lobe_token(lobe: Lobe, object: ObjectId) -> Token {
    let kind = match lobe.kind {
        LobeKind::Diffuse => Kind::D,
        LobeKind::Glossy => Kind::G,
        LobeKind::Specular => Kind::S,
    };
    let event = if lobe.transmission {
        Event::T
    } else {
        Event::R
    };
    Token::new(kind, event, object.0)
}

/// Token of a light vertex.
#[inline]
pub fn light_token(object: ObjectId) -> Token {
    Token::new(Kind::L, Event::None, object.0)
}

/// Token of the eye.
pub const EYE: Token = Token::new(Kind::E, Event::None, NO_OBJECT);
