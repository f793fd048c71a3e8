//! The edit stack compiled for one frame time: tracks evaluated, regions made concrete, every
//! enabled edit's filter compiled into one `FilterSet` (slot i = the i-th enabled edit), and
//! transforms as matrices — what the integrators consult while they build paths, with no
//! parsing on the hot path.

use crate::document::{
    Anchor, EditDocument, EditError, EditKind, Location, RegionShape, RetargetMode, Side,
    TransformTracks,
};
use pathspace_math::region::Region;
use pathspace_math::{Mat3, Mat4, Rgb, Vec3, luminance};
use pathspace_paths::{FilterSet, Pattern, RegionBits};

/// A colour change: scale, offset, hue rotation and saturation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorOp {
    /// RGB scale.
    pub scale: Vec3,
    /// RGB offset.
    pub offset: Vec3,
    /// Hue rotation in degrees.
    pub hue: f32,
    /// Saturation factor.
    pub saturation: f32,
}

impl ColorOp {
    /// Apply to a contribution: scale and offset, then saturation about the luminance, then a
    /// hue rotation about the grey axis (which keeps grey grey), then negative channels to 0
    /// (a saturated or rotated colour can leave the RGB cube; light is never negative).
    pub fn apply(&self, c: Rgb) -> Rgb {
        if c == Rgb::ZERO {
            // No matching light here: nothing to colour (an offset does not create light).
            return c;
        }
        let mut c = c * self.scale + self.offset;
        let y = luminance(c);
        c = Rgb::splat(y) + (c - Rgb::splat(y)) * self.saturation;
        if self.hue != 0.0 {
            let axis = Vec3::ONE.normalize();
            c = Mat3::from_axis_angle(axis, self.hue.to_radians()) * c;
        }
        c.max(Rgb::ZERO)
    }
}

/// One edit, ready for the integrators.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameEdit {
    /// Move where matching sub-paths land: y = `transform` · x.
    Retarget {
        /// Light or eye side.
        side: Side,
        /// Which vertices move.
        mode: RetargetMode,
        /// Source region index (into [`FrameEdits::regions`]).
        region: Option<usize>,
        /// The anchor point.
        anchor: Vec3,
        /// World-space affine map of the landing point.
        transform: Mat4,
        /// Control point and piece count of a bent segment.
        bend: Option<(Vec3, u32)>,
    },
    /// Change the colour of matching contributions.
    Color(ColorOp),
    /// A proxy of `object` placed at `transform` relative to it (also the `shadow_proxy`
    /// preset, for `L X_!{object} E`).
    Proxy {
        /// Object name.
        object: String,
        /// Proxy from object space.
        transform: Mat4,
    },
    /// Light linking (the `light_link` preset, filter `L_{light} X_{object}`): the light does
    /// not illuminate the object: paths whose first surface from the light is the object
    /// carry no light.
    LightLink {
        /// Object id of the light.
        light: u32,
        /// Object id of the object it does not light.
        object: u32,
    },
    /// Shadow linking (the `shadow_link` preset, filter `L_{light}`): the object casts no
    /// shadow from the light: the segment leaving the light ignores the object.
    ShadowLink {
        /// Object id of the light.
        light: u32,
        /// Object id of the object that casts no shadow from it.
        object: u32,
    },
}

/// The enabled edits of a document at one time.
#[derive(Clone, Debug)]
pub struct FrameEdits {
    /// Frame time in seconds.
    pub time: f32,
    /// Regions (index = region id of the filters).
    pub regions: Vec<Region>,
    /// Filters of the enabled edits, compiled together (pattern i = `edits[i]`).
    pub filters: FilterSet,
    /// Enabled edits in stack order: (name, edit).
    pub edits: Vec<(String, FrameEdit)>,
    /// Their filters' patterns, parallel to `edits`.
    pub patterns: Vec<Pattern>,
    /// Bit i: edit i is a retarget of the light side (`[0]`) or of the eye side (`[1]`).
    retarget_masks: [u64; 2],
}

/// The affine map of tracks at `t` about `anchor`: x ↦ anchor + translate + R S (x − anchor).
pub fn affine(t: &TransformTracks, time: f32, anchor: Vec3) -> Mat4 {
    let r = t.rotate.at(time);
    let rot = Mat4::from_rotation_z(r.z.to_radians())
        * Mat4::from_rotation_y(r.y.to_radians())
        * Mat4::from_rotation_x(r.x.to_radians());
    Mat4::from_translation(anchor + t.translate.at(time))
        * rot
        * Mat4::from_scale(t.scale.at(time))
        * Mat4::from_translation(-anchor)
}

impl FrameEdits {
    /// Compile `doc` at `time`; `object_origin(name)` gives an object's anchor point. A
    /// non-finite time is an error.
    pub fn compile(
        doc: &EditDocument,
        time: f32,
        object_origin: &dyn Fn(&str) -> Option<Vec3>,
    ) -> Result<Self, EditError> {
        if !time.is_finite() {
            return Err(EditError {
                file: None,
                location: Location::Path("(time)".into()),
                message: format!("the frame time must be a finite number of seconds, not {time}"),
            });
        }
        let regions: Vec<Region> = doc
            .regions
            .iter()
            .map(|r| match &r.shape {
                RegionShape::Sphere { center, radius } => Region::Sphere {
                    center: center.at(time),
                    radius: radius.at(time).abs(),
                },
                RegionShape::Box {
                    center,
                    half,
                    rotate,
                } => Region::oriented_box(center.at(time), half.at(time), rotate.at(time)),
            })
            .collect();
        let region_index = |name: &str| doc.regions.iter().position(|r| r.name == name);
        let mut patterns = vec![];
        let mut edits = vec![];
        for (i, e) in doc.edits.iter().enumerate().filter(|(_, e)| e.enabled) {
            let at = |what: &str| Location::Path(format!("edits[{i}].{what}"));
            let frame = match &e.kind {
                EditKind::Retarget {
                    side,
                    mode,
                    region,
                    anchor,
                    transform,
                    bend,
                } => {
                    let region = region.as_deref().and_then(region_index);
                    let anchor = match anchor {
                        Anchor::Region => region.map_or(Vec3::ZERO, |r| regions[r].center()),
                        Anchor::Point(p) => p.at(time),
                        Anchor::Object(o) => object_origin(o).ok_or_else(|| EditError {
                            file: None,
                            location: at("anchor.object"),
                            message: format!("unknown object '{o}'"),
                        })?,
                    };
                    FrameEdit::Retarget {
                        side: *side,
                        mode: *mode,
                        region,
                        anchor,
                        transform: affine(transform, time, anchor),
                        bend: bend.as_ref().map(|b| (b.control.at(time), b.segments)),
                    }
                }
                EditKind::Color {
                    scale,
                    offset,
                    hue,
                    saturation,
                } => FrameEdit::Color(ColorOp {
                    scale: scale.at(time),
                    offset: offset.at(time),
                    hue: hue.at(time),
                    saturation: saturation.at(time),
                }),
                EditKind::Proxy { object, transform }
                | EditKind::ShadowProxy { object, transform } => {
                    let origin = object_origin(object).ok_or_else(|| EditError {
                        file: None,
                        location: at("object"),
                        message: format!("unknown object '{object}'"),
                    })?;
                    FrameEdit::Proxy {
                        object: object.clone(),
                        transform: affine(transform, time, origin),
                    }
                }
                EditKind::LightLink { light, object } => FrameEdit::LightLink {
                    light: light.id,
                    object: object.id,
                },
                EditKind::ShadowLink { light, object } => FrameEdit::ShadowLink {
                    light: light.id,
                    object: object.id,
                },
            };
            patterns.push(e.filter.pattern.clone());
            edits.push((e.name.clone(), frame));
        }
        let filters = FilterSet::compile(&patterns).map_err(|e| EditError {
            file: None,
            location: Location::Path("edits".into()),
            message: format!("the filters do not compile together: {e}"),
        })?;
        let mut retarget_masks = [0u64; 2];
        for (i, (_, e)) in edits.iter().enumerate() {
            if let FrameEdit::Retarget { side, .. } = e {
                retarget_masks[(*side == Side::Eye) as usize] |= 1 << i;
            }
        }
        Ok(Self {
            time,
            regions,
            filters,
            edits,
            patterns,
            retarget_masks,
        })
    }

    /// Bit i set: edit i is a retarget of `side` (the filters hold at most 64 edits).
    #[inline]
    pub fn retargets_on(&self, side: Side) -> u64 {
        self.retarget_masks[(side == Side::Eye) as usize]
    }

    /// The filters' regions (for direction `dir`'s automaton) that contain `p`.
    #[inline]
    pub fn regions_at(&self, dir: pathspace_paths::Direction, p: Vec3) -> RegionBits {
        self.filters
            .regions_at(dir, p.to_array(), &|r, q| self.in_region(r, q))
    }

    /// Region test for the filters: whether `p` lies in region `id`.
    #[inline]
    pub fn in_region(&self, id: u32, p: [f32; 3]) -> bool {
        self.regions
            .get(id as usize)
            .is_some_and(|r| r.contains(Vec3::from_array(p)))
    }
}
