//! The step every sub-path builder shares: find the next vertex along a ray — picking proxy
//! representations for the path — and let the retarget edits that apply there move it.

use crate::bsdf::Bsdf;
use crate::interaction::SurfaceInteraction;
use crate::proxy::ProxyPath;
use crate::retarget::{Retargeted, Retargets};
use crate::scene::RenderScene;
use pathspace_math::{Pcg32, Ray, Vec3};
use pathspace_paths::MatchState;

/// Where a sub-path goes next.
pub enum Next {
    /// The ray left the scene.
    Miss,
    /// A retarget re-aimed the segment and it left the scene.
    Lost,
    /// The next vertex, its BSDF, and whether a retarget moved it there.
    Hit(SurfaceInteraction, Bsdf, bool),
}

/// The next vertex along `ray`: with `linked`, proxies are picked for the path (pass `None` for
/// primary rays, which see originals only); with `retarget` (the edits and the sub-path's state
/// before this vertex), the vertex is moved by the edits that apply, re-aimed from `from`
/// (position, normal of the vertex the segment starts at).
#[inline(always)]
pub fn next_vertex(
    scene: &RenderScene,
    ray: &Ray,
    linked: Option<&mut ProxyPath>,
    retarget: Option<(&Retargets, MatchState)>,
    from: (Vec3, Vec3),
    rng: &mut Pcg32,
) -> Next {
    let found = match linked {
        Some(l) => l.intersect(scene, ray, rng),
        None => scene.intersect(ray),
    };
    let Some(si) = found else {
        return Next::Miss;
    };
    let bsdf = scene.bsdf(&si);
    if let Some((r, state)) = retarget {
        let smooth_at = |h: &SurfaceInteraction| scene.bsdf(h).has_smooth();
        match r.apply(scene, state, &si, bsdf.has_smooth(), from, &smooth_at) {
            Retargeted::Unchanged => {}
            Retargeted::Moved(hit) => {
                let bsdf = scene.bsdf(&hit);
                return Next::Hit(hit, bsdf, true);
            }
            Retargeted::Lost => return Next::Lost,
        }
    }
    Next::Hit(si, bsdf, false)
}
