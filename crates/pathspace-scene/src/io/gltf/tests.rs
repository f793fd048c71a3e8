//! Tests of the glTF loader on the fixtures in scenes/gltf.
