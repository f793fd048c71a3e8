//! Time to apply a changed proxy edit to a session (what dragging a proxy costs), on the
//! caustic box with a proxy of the glass bunny (a 70k-triangle mesh).
use pathspace_render::{Estimator, PerspectiveCamera, RenderScene, Session, SessionSettings};
use std::sync::Arc;
use std::time::Instant;
fn main() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ));
    let camera = PerspectiveCamera::new(&scene.scene.camera, 64, 64, 0.0);
    let mut s = Session::new(
        scene.clone(),
        camera,
        None,
        SessionSettings::new(Estimator::Path),
    );
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let origin = |n: &str| scene.scene.object_center(scene.scene.find_object(n)?);
    let mut times = vec![];
    for k in 0..20 {
        let text = format!(
            r#"{{"version": 1, "edits": [{{"type": "shadow_proxy", "object": "glass_bunny",
                 "transform": {{"translate": [{}, 0, 0]}}}}]}}"#,
            k as f32 * 0.01
        );
        let doc = pathspace_edit::EditDocument::parse(&text, &names, &lights).unwrap();
        let frame = Arc::new(pathspace_edit::FrameEdits::compile(&doc, 0.0, &origin).unwrap());
        let t = Instant::now();
        s.set_edits(Some(frame)).unwrap();
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "set_edits with a proxy of the bunny: median {:.2} ms, min {:.2} ms",
        times[10], times[0]
    );
}
