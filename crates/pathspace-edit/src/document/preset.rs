//! Light- and shadow-linking presets: edits with a fixed filter ([`EditKind::preset_filter`]),
//! read and written as the user wrote them (`light`, `object`, `transform`), never expanded.

use super::error::Result;
use super::keyword::EditType;
use super::model::EditKind;
use super::read::{Reader, field, required_transform};
use serde_json::{Map, Value};

/// The parameters of a preset of type `ty`, the edit object `m` at `path`.
pub(super) fn read(
    r: &Reader,
    ty: EditType,
    m: &Map<String, Value>,
    path: &str,
) -> Result<EditKind> {
    let object = |what: &str| field(m, path, "object", what, |a| r.object_ref(a));
    let light = || {
        field(m, path, "light", "the name of a light (an emitter)", |a| {
            r.light_ref(a)
        })
    };
    Ok(match ty {
        EditType::LightLink => EditKind::LightLink {
            light: light()?,
            object: object("the name of the object the light does not light")?,
        },
        EditType::ShadowLink => EditKind::ShadowLink {
            light: light()?,
            object: object("the name of the object that casts no shadow from the light")?,
        },
        EditType::ShadowProxy => EditKind::ShadowProxy {
            object: object("the name of the object whose shadow moves")?.name,
            transform: required_transform(m, path, "where the shadow's proxy goes")?,
        },
        EditType::Retarget | EditType::Color | EditType::Proxy => {
            unreachable!("not a preset: {ty:?}")
        }
    })
}
