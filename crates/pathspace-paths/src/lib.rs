//! The path notation engine of pathspace: extended Heckbert expressions (light → eye) and OSL
//! light path expressions (eye → light), parsed into one syntax tree and compiled to automata
//! that step one vertex at a time.

mod anchor;
pub mod ast;
pub mod error;
mod grammar;
pub mod names;
pub mod parse;
pub mod token;

pub use ast::{KindSet, Node, ObjectSet, Pattern, VertexPred};
pub use error::PatternError;
pub use names::Names;
pub use parse::parse;
pub use token::{Event, Kind, MAX_PATH, NO_OBJECT, PathPrefix, Token};
pub mod describe;
pub mod dfa;
pub mod lpe;
pub mod matcher;
pub mod nfa;
pub mod print;

pub use describe::describe;
pub use lpe::parse_lpe;
pub use matcher::{Direction, FilterSet, MatchState, RegionBits, Status};
pub use print::print;
