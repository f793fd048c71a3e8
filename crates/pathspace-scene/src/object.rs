//! Object identities: every shape instance and every light has a stable id (its order in the
//! scene file) and a name (the file's `id`, else generated). Path expressions use either.

/// Stable object id: the object's position in the scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectId(pub u32);

/// What an object is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectKind {
    /// A shape; index into [`crate::Scene::shapes`].
    Shape(usize),
    /// A light without geometry; index into [`crate::Scene::lights`].
    Light(usize),
}

impl ObjectKind {
    /// Short label used for generated names.
    pub fn label(&self) -> &'static str {
        match self {
            ObjectKind::Shape(_) => "shape",
            ObjectKind::Light(_) => "light",
        }
    }
}

/// Id, name and kind of one object.
#[derive(Clone, Debug)]
pub struct ObjectInfo {
    /// Stable id.
    pub id: ObjectId,
    /// Unique name.
    pub name: String,
    /// Shape or light.
    pub kind: ObjectKind,
}
