//! Named constants that Mitsuba 3 scene files may use: refractive indices of dielectrics and
//! RGB complex IORs of conductors.

use pathspace_math::Rgb;

/// Index of refraction of a named dielectric (Mitsuba's `ior.h` table).
pub fn lookup_ior(name: &str) -> Option<f32> {
    Some(match name.to_ascii_lowercase().as_str() {
        "vacuum" => 1.0,
        "helium" => 1.000036,
        "hydrogen" => 1.000132,
        "air" => 1.000277,
        "carbon dioxide" => 1.00045,
        "water" => 1.333,
        "acetone" => 1.36,
        "ethanol" => 1.361,
        "carbon tetrachloride" => 1.461,
        "glycerol" => 1.4729,
        "benzene" => 1.501,
        "silicone oil" => 1.52045,
        "bromine" => 1.661,
        "water ice" => 1.31,
        "fused quartz" => 1.458,
        "pyrex" => 1.470,
        "acrylic glass" => 1.49,
        "polypropylene" => 1.49,
        "bk7" => 1.5046,
        "sodium chloride" => 1.544,
        "amber" => 1.55,
        "pet" => 1.5750,
        "diamond" => 2.419,
        _ => return None,
    })
}

/// Names accepted by [`lookup_ior`].
pub const IOR_NAMES: &str = "vacuum, helium, hydrogen, air, carbon dioxide, water, acetone, ethanol, carbon tetrachloride, \
glycerol, benzene, silicone oil, bromine, water ice, fused quartz, pyrex, acrylic glass, polypropylene, bk7, \
sodium chloride, amber, pet, diamond";

/// RGB (eta, k) of a named conductor; `none` is the perfect mirror (eta 0, k 1).
/// Values are the spectral data integrated against the Rec. 709 primaries (as used by pbrt
/// and Mitsuba's RGB variants, rounded to three decimals).
pub fn lookup_conductor(name: &str) -> Option<(Rgb, Rgb)> {
    let (eta, k) = match name {
        "none" => ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
        "Au" => ([0.143, 0.374, 1.442], [3.983, 2.385, 1.603]),
        "Ag" => ([0.155, 0.117, 0.138], [4.828, 3.122, 2.147]),
        "Cu" => ([0.200, 0.924, 1.102], [3.912, 2.452, 2.142]),
        "Al" => ([1.657, 0.880, 0.521], [9.224, 6.270, 4.837]),
        _ => return None,
    };
    Some((Rgb::from_array(eta), Rgb::from_array(k)))
}

/// Names accepted by [`lookup_conductor`].
pub const CONDUCTOR_NAMES: &str = "none, Au, Ag, Cu, Al";
