//! Images as numpy arrays: `(height, width, 3)` float32, linear RGB, row 0 at the top.

use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pathspace_math::Rgb;
use pathspace_render::RgbImage;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// An image as a new `(height, width, 3)` float32 array.
pub fn to_numpy<'py>(py: Python<'py>, img: &RgbImage) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let flat: Vec<f32> = img.pixels.iter().flat_map(|p| p.to_array()).collect();
    PyArray1::from_vec(py, flat).reshape([img.height, img.width, 3])
}

/// An `(height, width, 3)` array as an image.
fn from_numpy(a: &PyReadonlyArray3<'_, f32>) -> PyResult<RgbImage> {
    let [h, w, c] = a.shape() else {
        unreachable!("a 3-d array")
    };
    if *c != 3 {
        return Err(crate::error(format!(
            "expected an image of shape (height, width, 3), found (…, …, {c})"
        )));
    }
    let a = a.as_array();
    let mut img = RgbImage::new(*w, *h);
    for (i, p) in img.pixels.iter_mut().enumerate() {
        let (y, x) = (i / w, i % w);
        *p = Rgb::new(a[[y, x, 0]], a[[y, x, 1]], a[[y, x, 2]]);
    }
    Ok(img)
}

/// Read an EXR's `R`, `G`, `B` channels, or those of `layer` (`LAYER.R`, ...), as an array.
#[pyfunction]
#[pyo3(signature = (path, layer=None))]
pub fn read_exr<'py>(
    py: Python<'py>,
    path: PathBuf,
    layer: Option<&str>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let img = py
        .detach(|| pathspace_render::read_exr(&path, layer))
        .map_err(crate::error)?;
    to_numpy(py, &img)
}

/// Write an image by extension: `.exr` (linear, with `layers` as `NAME.R/G/B` channels) or
/// `.png` (sRGB, beauty only), atomically.
#[pyfunction]
#[pyo3(signature = (path, image, layers=None))]
pub fn write_image(
    py: Python<'_>,
    path: PathBuf,
    image: PyReadonlyArray3<'_, f32>,
    layers: Option<Bound<'_, PyDict>>,
) -> PyResult<()> {
    let beauty = from_numpy(&image)?;
    let layers = (layers.iter().flat_map(|d| d.iter()))
        .map(|(n, a)| Ok((n.extract()?, from_numpy(&a.extract()?)?)))
        .collect::<PyResult<Vec<_>>>()?;
    py.detach(|| pathspace_render::write_image(&path, &beauty, &layers))
        .map_err(crate::error)
}
