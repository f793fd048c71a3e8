//! The page's files, embedded in the binary (no file is ever served from disk): a fixed table
//! of names, contents and media types. `vendor/three/` holds three.js r170 (MIT) for the 3D
//! view.

/// (name, contents, media type) of every asset.
const ASSETS: &[(&str, &[u8], &str)] = &[
    (
        "index.html",
        include_bytes!("../assets/index.html"),
        "text/html; charset=utf-8",
    ),
    (
        "style.css",
        include_bytes!("../assets/style.css"),
        "text/css; charset=utf-8",
    ),
    (
        "app.js",
        include_bytes!("../assets/app.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "protocol.js",
        include_bytes!("../assets/protocol.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "view.js",
        include_bytes!("../assets/view.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "panels.js",
        include_bytes!("../assets/panels.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "timeline.js",
        include_bytes!("../assets/timeline.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "view3d.js",
        include_bytes!("../assets/view3d.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "vendor/three/three.module.min.js",
        include_bytes!("../assets/vendor/three/three.module.min.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "vendor/three/OrbitControls.js",
        include_bytes!("../assets/vendor/three/OrbitControls.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "vendor/three/TransformControls.js",
        include_bytes!("../assets/vendor/three/TransformControls.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "vendor/three/LICENSE",
        include_bytes!("../assets/vendor/three/LICENSE"),
        "text/plain; charset=utf-8",
    ),
];

/// The asset called `name` and its media type.
pub fn get(name: &str) -> Option<(&'static [u8], &'static str)> {
    ASSETS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, bytes, mime)| (*bytes, *mime))
}

/// The names of all assets.
pub fn names() -> impl Iterator<Item = &'static str> {
    ASSETS.iter().map(|(n, _, _)| *n)
}
