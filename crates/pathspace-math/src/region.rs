//! Regions of world space that select vertices: spheres, oriented boxes, and unions of balls
//! (what a stroke drawn on the image becomes). Every region can be enlarged about its own
//! centres, and the enlarged region contains the original (discrimination ranking compares the
//! two). Shared by selection, by the notation's `@name` predicates and by edits.

use glam::{Mat3, Vec3};

/// A region of world space.
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// Ball of `radius` around `center`.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// Box with half extents `half` along the columns of `axes` (orthonormal) about `center`.
    Box {
        /// Centre.
        center: Vec3,
        /// Half extents.
        half: Vec3,
        /// Box axes as columns (world from box).
        axes: Mat3,
    },
    /// Union of balls (a stroke's surface points and their radii).
    Stroke {
        /// (centre, radius) of each ball.
        balls: Vec<(Vec3, f32)>,
    },
}

impl Region {
    /// Whether `p` lies in the region.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        match self {
            Region::Sphere { center, radius } => (p - *center).length_squared() <= radius * radius,
            Region::Box { center, half, axes } => {
                let local = axes.transpose() * (p - *center);
                local.abs().cmple(*half).all()
            }
            Region::Stroke { balls } => balls
                .iter()
                .any(|(c, r)| (p - *c).length_squared() <= r * r),
        }
    }

    /// The region scaled by `factor` ≥ 1 about its centre (about each ball's centre for a
    /// stroke), so that it contains the original.
    pub fn enlarged(&self, factor: f32) -> Region {
        let f = factor.max(1.0);
        match self {
            Region::Sphere { center, radius } => Region::Sphere {
                center: *center,
                radius: radius * f,
            },
            Region::Box { center, half, axes } => Region::Box {
                center: *center,
                half: *half * f,
                axes: *axes,
            },
            Region::Stroke { balls } => Region::Stroke {
                balls: balls.iter().map(|&(c, r)| (c, r * f)).collect(),
            },
        }
    }

    /// The region's centre (of a stroke: the mean of its ball centres).
    pub fn center(&self) -> Vec3 {
        match self {
            Region::Sphere { center, .. } | Region::Box { center, .. } => *center,
            Region::Stroke { balls } => {
                balls.iter().map(|b| b.0).sum::<Vec3>() / balls.len().max(1) as f32
            }
        }
    }

    /// A box rotated by Euler angles in degrees (about x, then y, then z, as Mitsuba's
    /// `rotate` elements applied in that order).
    pub fn oriented_box(center: Vec3, half: Vec3, degrees: Vec3) -> Region {
        let r = Mat3::from_rotation_z(degrees.z.to_radians())
            * Mat3::from_rotation_y(degrees.y.to_radians())
            * Mat3::from_rotation_x(degrees.x.to_radians());
        Region::Box {
            center,
            half: half.abs(),
            axes: r,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Pcg32;

    #[test]
    fn enlarged_regions_contain_the_original() {
        let regions = [
            Region::Sphere {
                center: Vec3::ONE,
                radius: 0.5,
            },
            Region::oriented_box(
                Vec3::ZERO,
                Vec3::new(1.0, 0.2, 0.5),
                Vec3::new(10.0, 45.0, 0.0),
            ),
            Region::Stroke {
                balls: vec![(Vec3::ZERO, 0.1), (Vec3::X, 0.3)],
            },
        ];
        let mut rng = Pcg32::new(1, 2);
        for r in &regions {
            let big = r.enlarged(1.5);
            let (mut inside, mut only_big) = (0, 0);
            for _ in 0..20_000 {
                let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - 2.0;
                if r.contains(p) {
                    inside += 1;
                    assert!(
                        big.contains(p),
                        "{r:?}: {p} in the region, not in the enlarged one"
                    );
                } else if big.contains(p) {
                    only_big += 1;
                }
            }
            assert!(inside > 20 && only_big > 20, "{r:?}: {inside} {only_big}");
        }
    }

    #[test]
    fn boxes_are_oriented() {
        let b = Region::oriented_box(
            Vec3::ZERO,
            Vec3::new(1.0, 0.1, 0.1),
            Vec3::new(0.0, 0.0, 90.0),
        );
        assert!(b.contains(Vec3::new(0.0, 0.9, 0.0)));
        assert!(!b.contains(Vec3::new(0.9, 0.0, 0.0)));
    }
}
