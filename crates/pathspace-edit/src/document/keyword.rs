//! Every keyword of the format, spelled once: one table per enum, read by the loader
//! ([`Keyword::from_keyword`]) and written by the writer ([`Keyword::keyword`]).

use super::model::{EditKind, RegionShape, RetargetMode, Side, Syntax};
use crate::track::Interp;

/// An enum written as a JSON string.
pub(crate) trait Keyword: Copy + PartialEq + Sized + 'static {
    /// What the keyword names, for messages ("edit type", "side", …).
    const WHAT: &'static str;
    /// Every variant and its keyword.
    const TABLE: &'static [(Self, &'static str)];

    /// The keyword of a variant.
    fn keyword(self) -> &'static str {
        Self::TABLE
            .iter()
            .find(|(v, _)| *v == self)
            .map(|(_, k)| *k)
            .expect("every variant is in its keyword table")
    }

    /// The variant a keyword names.
    fn from_keyword(keyword: &str) -> Option<Self> {
        Self::TABLE
            .iter()
            .find(|(_, k)| *k == keyword)
            .map(|(v, _)| *v)
    }

    /// The keywords for messages: `"a", "b" or "c"`.
    fn expected() -> String {
        let quoted: Vec<String> = Self::TABLE
            .iter()
            .map(|(_, k)| format!("\"{k}\""))
            .collect();
        match quoted.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        }
    }
}

/// The `"region"` of an anchor (the other anchors are an object or a point).
pub(crate) const ANCHOR_REGION: &str = "region";

/// The type of an edit, without its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EditType {
    Retarget,
    Color,
    Proxy,
    LightLink,
    ShadowLink,
    ShadowProxy,
}

impl EditType {
    /// Presets have a fixed filter: no `filter` or `syntax` field.
    pub(crate) fn is_preset(self) -> bool {
        matches!(
            self,
            EditType::LightLink | EditType::ShadowLink | EditType::ShadowProxy
        )
    }

    /// The fields of this type besides `type`, `name`, `enabled` (and `filter`, `syntax`).
    pub(crate) fn fields(self) -> &'static [&'static str] {
        match self {
            EditType::Retarget => &["side", "mode", "region", "anchor", "transform", "bend"],
            EditType::Color => &["scale", "offset", "hue", "saturation"],
            EditType::Proxy | EditType::ShadowProxy => &["object", "transform"],
            EditType::LightLink | EditType::ShadowLink => &["light", "object"],
        }
    }

    /// The type of an edit.
    pub(crate) fn of(kind: &EditKind) -> Self {
        match kind {
            EditKind::Retarget { .. } => EditType::Retarget,
            EditKind::Color { .. } => EditType::Color,
            EditKind::Proxy { .. } => EditType::Proxy,
            EditKind::LightLink { .. } => EditType::LightLink,
            EditKind::ShadowLink { .. } => EditType::ShadowLink,
            EditKind::ShadowProxy { .. } => EditType::ShadowProxy,
        }
    }
}

impl Keyword for EditType {
    const WHAT: &'static str = "edit type";
    const TABLE: &'static [(Self, &'static str)] = &[
        (EditType::Retarget, "retarget"),
        (EditType::Color, "color"),
        (EditType::Proxy, "proxy"),
        (EditType::LightLink, "light_link"),
        (EditType::ShadowLink, "shadow_link"),
        (EditType::ShadowProxy, "shadow_proxy"),
    ];
}

/// The type of a region, without its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RegionType {
    Sphere,
    Box,
}

impl RegionType {
    /// The type of a region.
    pub(crate) fn of(shape: &RegionShape) -> Self {
        match shape {
            RegionShape::Sphere { .. } => RegionType::Sphere,
            RegionShape::Box { .. } => RegionType::Box,
        }
    }
}

impl Keyword for RegionType {
    const WHAT: &'static str = "region type";
    const TABLE: &'static [(Self, &'static str)] =
        &[(RegionType::Sphere, "sphere"), (RegionType::Box, "box")];
}

impl Keyword for Syntax {
    const WHAT: &'static str = "syntax";
    const TABLE: &'static [(Self, &'static str)] =
        &[(Syntax::Heckbert, "heckbert"), (Syntax::Lpe, "lpe")];
}

impl Keyword for Side {
    const WHAT: &'static str = "side";
    const TABLE: &'static [(Self, &'static str)] = &[(Side::Light, "light"), (Side::Eye, "eye")];
}

impl Keyword for RetargetMode {
    const WHAT: &'static str = "mode";
    const TABLE: &'static [(Self, &'static str)] =
        &[(RetargetMode::Region, "region"), (RetargetMode::All, "all")];
}

impl Keyword for Interp {
    const WHAT: &'static str = "interpolation";
    const TABLE: &'static [(Self, &'static str)] =
        &[(Interp::Linear, "linear"), (Interp::Smooth, "smooth")];
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trips<K: Keyword + std::fmt::Debug>() {
        for (v, k) in K::TABLE {
            assert_eq!(v.keyword(), *k);
            assert_eq!(K::from_keyword(k), Some(*v));
        }
        let mut keywords: Vec<&str> = K::TABLE.iter().map(|(_, k)| *k).collect();
        keywords.sort_unstable();
        keywords.dedup();
        assert_eq!(
            keywords.len(),
            K::TABLE.len(),
            "{} keywords repeat",
            K::WHAT
        );
    }

    #[test]
    fn every_table_maps_both_ways() {
        round_trips::<EditType>();
        round_trips::<RegionType>();
        round_trips::<Syntax>();
        round_trips::<Side>();
        round_trips::<RetargetMode>();
        round_trips::<Interp>();
        assert_eq!(Side::expected(), r#""light" or "eye""#);
        assert_eq!(
            EditType::expected(),
            r#""retarget", "color", "proxy", "light_link", "shadow_link" or "shadow_proxy""#
        );
    }
}
