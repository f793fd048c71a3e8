//! An inspection (paper §4.2): trace photons (SPPM with path records) or importons, and bin
//! those that the selector takes by path class, ready to rank. `pathspace inspect` and the
//! Python bindings run it; the session is kept for highlight images and bundles.

use crate::class::Side;
use crate::histogram::{Histogram, Selector};
use crate::importons::trace_importons;
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RecordBlock, RenderScene, Session, SessionSettings,
};
use std::sync::Arc;

/// What an inspection traces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InspectOptions {
    /// Bin photons or importons.
    pub side: Side,
    /// SPPM iterations (or importon passes).
    pub iterations: u32,
    /// Photons per iteration (0 = one per pixel).
    pub photons: u64,
    /// Seed of the random streams.
    pub seed: u64,
    /// Depth limits.
    pub path: PathSettings,
    /// Also render the SPPM beauty image (and keep importons) on the eye side, for highlight
    /// images and bundles.
    pub render: bool,
}

/// The binned records, the session that traced the photons, and the importons traced.
pub struct Inspection {
    /// The records the selector took, by class.
    pub histogram: Histogram,
    /// The SPPM session (iterated for the light side or when asked to render).
    pub session: Session,
    /// Importon blocks, kept when the eye side renders.
    pub importons: Vec<RecordBlock>,
}

/// Run an inspection; `progress(i)` is called before iteration `i`. Call it inside the rayon
/// pool that should do the work.
pub fn inspect(
    scene: &Arc<RenderScene>,
    camera: &PerspectiveCamera,
    selector: Selector,
    o: &InspectOptions,
    progress: &dyn Fn(u32),
) -> Inspection {
    let mut histogram = Histogram::new(o.side, selector);
    let mut importons = vec![];
    let light = o.side == Side::Light;
    let settings = SessionSettings {
        path: o.path,
        seed: o.seed,
        photons: o.photons,
        records: if light { 256 << 20 } else { 0 },
        ..SessionSettings::new(Estimator::Sppm)
    };
    let mut session = Session::new(scene.clone(), camera.clone(), None, settings);
    for it in 0..o.iterations {
        progress(it);
        if light || o.render {
            session.iterate();
        }
        if light {
            let records = session.records().into_iter().flat_map(|r| r.blocks());
            histogram.add_blocks(records.filter(|b| b.iteration == it));
        } else {
            let block = trace_importons(scene, camera, 1, 8, o.seed, it);
            histogram.add_block(&block);
            if o.render {
                importons.push(block);
            }
        }
    }
    Inspection {
        histogram,
        session,
        importons,
    }
}

impl Inspection {
    /// An error when nothing was selected: what to change. `objects` are the names of an
    /// object-order selection, as given.
    pub fn check_selected(&self, objects: Option<&[String]>) -> Result<(), String> {
        if self.histogram.photons() > 0 {
            return Ok(());
        }
        let light = self.histogram.side() == Side::Light;
        let what = if light { "photon" } else { "importon" };
        let emitted = self.histogram.emitted();
        Err(match objects {
            Some(objects) => format!(
                "nothing visits {} in that order: no {what} of {emitted} traced does; list the \
                 objects in the order {} meets them, or run more iterations",
                objects.join(", "),
                if light { "light" } else { "the eye" },
            ),
            None => format!(
                "nothing lands in the selection: no {what} of {emitted} traced reaches it; \
                 enlarge the region, move it onto lit geometry, or run more iterations"
            ),
        })
    }
}
