//! Buffers and accessors: buffers from the GLB chunk, data URIs or files beside the scene;
//! accessors checked against their buffer views before reading, and their values for finiteness.

use super::Loader;
use crate::error::SceneError;
use gltf::accessor::Accessor;
use gltf::buffer::Source;
use std::path::Path;

/// The bytes of every buffer, each at least as long as the file declares.
pub fn load_buffers(
    loader: &mut Loader,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<Vec<u8>>, SceneError> {
    let mut out = vec![];
    let doc = loader.doc.clone();
    for buffer in doc.buffers() {
        let i = buffer.index();
        let data = match buffer.source() {
            Source::Bin => blob.take().ok_or_else(|| {
                loader.invalid(format!(
                    "buffer {i} refers to the GLB binary chunk, which the file does not have"
                ))
            })?,
            Source::Uri(uri) if uri.starts_with("data:") => {
                gltf::buffer::Data::from_source(Source::Uri(uri), None)
                    .map_err(|e| loader.invalid(format!("buffer {i}: bad data URI: {e}")))?
                    .0
            }
            Source::Uri(uri) => {
                let path = resolve(loader, uri, &format!("buffer {i}"))?;
                std::fs::read(&path).map_err(|e| SceneError::Asset {
                    at: at(loader.file),
                    path: path.clone(),
                    message: format!("buffer {i}: {e}"),
                })?
            }
        };
        if data.len() < buffer.length() {
            return Err(loader.invalid(format!(
                "buffer {i} has {} bytes, but the file declares byteLength {}",
                data.len(),
                buffer.length()
            )));
        }
        out.push(data);
    }
    Ok(out)
}

/// The file a relative URI names (percent-decoded), checked against `--confine`.
pub fn resolve(
    loader: &mut Loader,
    uri: &str,
    what: &str,
) -> Result<std::path::PathBuf, SceneError> {
    let name = percent_decode(uri);
    let p = Path::new(&name);
    let path = if p.is_absolute() {
        p.to_path_buf()
    } else {
        loader.base_dir.join(p)
    };
    if loader.options.confine && !crate::io::is_inside(&loader.base_dir, &path) {
        return Err(loader.invalid(format!(
            "{what}: '{uri}' is outside the scene's folder (refused by --confine)"
        )));
    }
    loader.files.push(path.clone());
    Ok(path)
}

fn at(file: &Path) -> crate::SourceLocation {
    crate::SourceLocation {
        file: file.to_path_buf(),
        pos: None,
    }
}

/// `%XX` escapes of a URI replaced by their bytes.
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Check that accessor `a` (described as `what` in messages) lies within its buffer view and
/// buffer, is dense and has at least one element.
pub fn check_accessor(loader: &Loader, a: &Accessor, what: &str) -> Result<(), SceneError> {
    let i = a.index();
    let fail = |m: &str| Err(loader.invalid(format!("accessor {i} ({what}): {m}")));
    if a.sparse().is_some() {
        return fail("sparse accessors are not supported");
    }
    if a.count() == 0 {
        return fail("count is 0");
    }
    let Some(view) = a.view() else {
        return fail("has no bufferView");
    };
    let size = a.size();
    let stride = view.stride().unwrap_or(size);
    let needed = (a.count() - 1)
        .checked_mul(stride)
        .and_then(|n| n.checked_add(size))
        .and_then(|n| n.checked_add(a.offset()));
    if needed.is_none_or(|n| n > view.length()) {
        return fail(&format!(
            "{} elements of {size} bytes (stride {stride}) at offset {} exceed bufferView {} of {} bytes",
            a.count(),
            a.offset(),
            view.index(),
            view.length()
        ));
    }
    let buffer_len = loader.buffers[view.buffer().index()].len();
    if view
        .offset()
        .checked_add(view.length())
        .is_none_or(|n| n > buffer_len)
    {
        return fail(&format!(
            "bufferView {} (offset {}, {} bytes) exceeds buffer {} of {buffer_len} bytes",
            view.index(),
            view.offset(),
            view.length(),
            view.buffer().index()
        ));
    }
    Ok(())
}

/// Check that every value of accessor `a` is finite.
pub fn check_finite<const N: usize>(
    loader: &Loader,
    a: &Accessor,
    what: &str,
    values: &[[f32; N]],
) -> Result<(), SceneError> {
    match values.iter().position(|v| !v.iter().all(|x| x.is_finite())) {
        None => Ok(()),
        Some(k) => Err(loader.invalid(format!(
            "accessor {} ({what}): element {k} is not finite ({:?})",
            a.index(),
            values[k]
        ))),
    }
}

/// An accessor that turned out unreadable after the checks (wrong type for its use).
pub fn unreadable(loader: &Loader, a: &Accessor, what: &str) -> SceneError {
    loader.invalid(format!(
        "accessor {} ({what}): component type {:?} / {:?} is not allowed here",
        a.index(),
        a.data_type(),
        a.dimensions()
    ))
}
