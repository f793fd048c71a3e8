//! `pathspace info`: what a scene contains.

use anyhow::Result;
use pathspace_scene::{LightKind, ObjectKind, Scene};
use std::path::PathBuf;

/// Arguments of `pathspace info`.
#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// Scene file (Mitsuba 3 XML, or glTF 2.0 .gltf/.glb).
    pub scene: PathBuf,
    /// Set a scene parameter, like Mitsuba's -D (repeatable): NAME=VALUE.
    #[arg(short = 'D', value_parser = crate::render::parse_param)]
    pub define: Vec<(String, String)>,
    /// glTF: the camera to describe, by node or camera name (default: the first).
    #[arg(long)]
    pub camera: Option<String>,
}

/// Print the scene summary.
pub fn run(a: InfoArgs) -> Result<()> {
    let options = pathspace_scene::io::LoadOptions {
        camera: a.camera.clone(),
        ..Default::default()
    };
    let loaded = pathspace_scene::io::load_scene(&a.scene, &a.define, &options)?;
    if let Some(rig) = &loaded.rig {
        println!(
            "animated: {} channels over {:.3} s",
            rig.channels.len(),
            rig.duration()
        );
    }
    let scene = loaded.scene;
    print!("{}", describe(&scene));
    Ok(())
}

fn describe(s: &Scene) -> String {
    let mut out = String::new();
    let f = &s.settings.film;
    out += &format!(
        "film {}x{}, {} spp, integrator {} (max_depth {}, rr_depth {})\n",
        f.width,
        f.height,
        s.settings.spp,
        s.settings.integrator.kind,
        s.settings.integrator.max_depth,
        s.settings.integrator.rr_depth
    );
    let c = &s.camera;
    let pos = c.to_world.at(0.0).point(pathspace_math::Vec3::ZERO);
    let dir = c
        .to_world
        .at(0.0)
        .vector(pathspace_math::Vec3::Z)
        .normalize();
    out += &format!(
        "camera perspective fov {} ({:?}) at ({:.3}, {:.3}, {:.3}) looking ({:.3}, {:.3}, {:.3})\n",
        c.fov, c.fov_axis, pos.x, pos.y, pos.z, dir.x, dir.y, dir.z
    );
    out += "objects:\n";
    out += &format!(
        "  {:>4}  {:<24} {:<10} {:<20} {}\n",
        "id", "name", "shape", "material", "lobes"
    );
    for o in &s.objects {
        match o.kind {
            ObjectKind::Shape(i) => {
                let sh = &s.shapes[i];
                let m = &s.materials[sh.material.0 as usize];
                let mut lobes = m.lobes().describe();
                if sh.emission.is_some() {
                    lobes += " + L (area)";
                }
                out += &format!(
                    "  {:>4}  {:<24} {:<10} {:<20} {}\n",
                    o.id.0,
                    o.name,
                    sh.type_name,
                    format!(
                        "{} ({})",
                        s.material_names[sh.material.0 as usize],
                        m.type_name()
                    ),
                    lobes
                );
            }
            ObjectKind::Light(l) => {
                out += &format!(
                    "  {:>4}  {:<24} {:<10} {:<20} L\n",
                    o.id.0,
                    o.name,
                    "-",
                    s.lights[l].kind.type_name()
                );
            }
        }
    }
    out += "lights:\n";
    for l in &s.lights {
        let detail = match &l.kind {
            LightKind::Area { radiance, .. } => format!("radiance {}", triple(*radiance)),
            LightKind::Point {
                position,
                intensity,
            } => format!("at {}, intensity {}", triple(*position), triple(*intensity)),
            LightKind::Spot {
                intensity,
                cutoff_angle,
                beam_width,
                ..
            } => format!(
                "intensity {}, cutoff {cutoff_angle}°, beam {beam_width}°",
                triple(*intensity)
            ),
            LightKind::Directional {
                direction,
                irradiance,
            } => format!(
                "direction {}, irradiance {}",
                triple(*direction),
                triple(*irradiance)
            ),
            LightKind::Constant { radiance } => format!("radiance {}", triple(*radiance)),
            LightKind::EnvMap { map, scale, .. } => {
                format!("{} x {} lat-long map, scale {scale}", map.width, map.height)
            }
        };
        out += &format!(
            "  {:>4}  {:<24} {:<10} {}\n",
            l.object.0,
            s.object_name(l.object),
            l.kind.type_name(),
            detail
        );
    }
    out
}

/// A vector or colour as `(x, y, z)`.
fn triple(v: pathspace_math::Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}
