//! Animatable parameters. A track holds a value over time; scene files give static values,
//! the edit document adds keyframes.

/// A value that may vary over time.
#[derive(Clone, Debug, PartialEq)]
pub enum Track<T> {
    /// The same value at every time.
    Constant(T),
}

impl<T: Clone> Track<T> {
    /// The value at time `t` (seconds).
    pub fn at(&self, _t: f32) -> T {
        match self {
            Track::Constant(v) => v.clone(),
        }
    }
}

impl<T> From<T> for Track<T> {
    fn from(v: T) -> Self {
        Track::Constant(v)
    }
}
