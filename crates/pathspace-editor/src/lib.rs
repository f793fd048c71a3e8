//! The interactive editor (`pathspace edit`, DESIGN.md "The editor"): a local web server that
//! owns the scene, the edit document and one progressive session, streams tone-mapped preview
//! frames to every connected page, and applies document operations (validated like files,
//! undoable) from any of them. The protocol is docs/editor-protocol.md.

pub mod assets;
pub mod meshes;
pub mod ops;
pub mod render_loop;
pub mod server;
pub mod tone;

pub use render_loop::Preview;
pub use server::{Editor, EditorConfig, EditorError, MAX_MESSAGE, Poser};
pub use tone::Tonemap;
