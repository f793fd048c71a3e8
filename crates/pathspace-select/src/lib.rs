//! Selecting light transport (paper §4.2): regions, flux histograms of the path classes of the
//! photons or importons that land there, contribution and discrimination ranking, object-order
//! selection, and highlight images. Above rendering: it reads SPPM's path records and traces
//! importons, and turns every ranked class into a filter expression of `pathspace-paths`.

pub mod bundle;
pub mod bundle_image;
pub mod class;
pub mod highlight;
pub mod histogram;
pub mod importons;
pub mod inspect;
pub mod rank;
pub mod region;
pub mod region_spec;

pub use bundle::{BundleOptions, Bundles, SelectedPath, bundle, object_color, selected_paths};
pub use bundle_image::draw_bundles;
pub use class::{Class, ExactClass, Grouping, Side, Step};
pub use highlight::{heat_map, highlight, ramp};
pub use histogram::{Bin, Histogram, Selector};
pub use importons::trace_importons;
pub use inspect::{InspectOptions, Inspection, inspect};
pub use rank::{Entry, RankOptions, Ranking, rank};
pub use region::{Region, StrokeRadius, stroke_region};
pub use region_spec::parse_region;
