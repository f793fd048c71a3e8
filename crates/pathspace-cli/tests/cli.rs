//! End-to-end tests of the `pathspace` binary: renders, scene listings, and clear one-line
//! errors (file, line and column) with no output file left behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pathspace"))
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pathspace-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Run `render` on `scene_text` (written to a temporary folder); the command must fail with a
/// single error line containing `expect`, and leave no image behind.
fn assert_render_fails(name: &str, scene_text: &str, extra: &[&str], expect: &str) {
    let dir = temp_dir(name);
    let scene = dir.join("scene.xml");
    std::fs::write(&scene, scene_text).unwrap();
    let out = dir.join("out.exr");
    let o = bin()
        .arg("render")
        .arg(&scene)
        .args(extra)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success(), "{name}: expected failure");
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "{name}: expected one error line, got {err:?}"
    );
    assert!(
        lines[0].contains(expect),
        "{name}: {:?} does not contain {expect:?}",
        lines[0]
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{name}: files left behind: {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

const SMALL: &str = r#"<scene version="3.0.0">
<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
SHAPE
</scene>"#;

#[test]
fn malformed_xml_is_reported_with_line_and_column() {
    assert_render_fails(
        "xml",
        "<scene>\n  <shape type=\"sphere\">\n</scene>\n",
        &[],
        "scene.xml:3:",
    );
}

#[test]
fn unknown_plugin_is_reported_with_its_position() {
    let text = SMALL.replace(
        "SHAPE",
        "<shape type=\"sphere\">\n  <bsdf type=\"hair\"/>\n</shape>",
    );
    assert_render_fails(
        "plugin",
        &text,
        &[],
        "scene.xml:4:3: unsupported bsdf type 'hair'",
    );
}

#[test]
fn missing_mesh_is_reported_with_the_referencing_element() {
    let text = SMALL.replace(
        "SHAPE",
        "<shape type=\"ply\">\n  <string name=\"filename\" value=\"missing.ply\"/>\n</shape>",
    );
    assert_render_fails("mesh", &text, &[], "scene.xml:4:3: cannot load");
}

#[test]
fn bad_sample_counts_are_rejected_before_rendering() {
    let text = SMALL.replace("SHAPE", "");
    assert_render_fails("spp0", &text, &["--spp", "0"], "--spp");
    assert_render_fails(
        "sppx",
        &text,
        &["--spp", "many"],
        "invalid value 'many' for '--spp",
    );
}

#[test]
fn unsupported_output_format_is_rejected_before_rendering() {
    let dir = temp_dir("format");
    let o = bin()
        .arg("render")
        .arg(workspace().join("scenes/cornell-box.xml"))
        .arg("-o")
        .arg(dir.join("x.tiff"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("unsupported output format"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn renders_the_bundled_cornell_box_to_png_and_exr_deterministically() {
    let dir = temp_dir("render");
    let scene = workspace().join("scenes/cornell-box.xml");
    let run = |threads: &str, out: &Path| {
        let o = bin()
            .arg("render")
            .arg(&scene)
            .args([
                "--spp",
                "4",
                "--width",
                "48",
                "--height",
                "32",
                "--seed",
                "5",
                "--threads",
                threads,
                "-q",
                "-o",
            ])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run("1", &dir.join("a.exr"));
    run("2", &dir.join("b.exr"));
    run("2", &dir.join("c.png"));
    let (a, b) = (
        std::fs::read(dir.join("a.exr")).unwrap(),
        std::fs::read(dir.join("b.exr")).unwrap(),
    );
    assert_eq!(a, b, "EXR bytes differ between 1 and 2 threads");
    let png = std::fs::read(dir.join("c.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let img = pathspace_render::read_exr(&dir.join("a.exr"), None).unwrap();
    assert_eq!((img.width, img.height), (48, 32));
    assert!(
        img.mean().min_element() > 0.0,
        "the box should not be black"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn info_lists_objects_lights_and_lobes() {
    let o = bin()
        .arg("info")
        .arg(workspace().join("scenes/caustic-box.xml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "glass_bunny",
        "obj",
        "S^R S^T",
        "glossy_floor (roughplastic)",
        "D^R G^R",
        "key_spot",
        "spot",
        "fill_light",
        "+ L (area)",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

/// A small linear image from RGB triples.
fn rgb_image(width: usize, height: usize, pixels: &[[f32; 3]]) -> pathspace_render::RgbImage {
    assert_eq!(pixels.len(), width * height);
    pathspace_render::RgbImage {
        width,
        height,
        pixels: pixels
            .iter()
            .map(|p| pathspace_math::Rgb::from_array(*p))
            .collect(),
    }
}

fn compare(args: &[&Path]) -> Output {
    bin().arg("compare").args(args).output().unwrap()
}

#[test]
fn compare_prints_rel_mse_and_luminance_ratio_and_rejects_bad_inputs() {
    let dir = temp_dir("compare");
    let reference = rgb_image(
        3,
        2,
        &[
            [1.0, 1.0, 1.0],
            [0.5, 0.25, 0.125],
            [0.0, 0.0, 0.0],
            [2.0, 4.0, 1.0],
            [0.1, 0.2, 0.3],
            [8.0, 0.0, 0.5],
        ],
    );
    let judged = rgb_image(
        3,
        2,
        &[
            [1.5, 1.0, 0.5],
            [0.5, 0.5, 0.125],
            [0.25, 0.0, 0.0],
            [1.0, 4.0, 3.0],
            [0.1, 0.2, 0.3],
            [6.0, 0.5, 0.5],
        ],
    );
    let (a, r) = (dir.join("a.exr"), dir.join("ref.exr"));
    pathspace_render::write_image(&a, &judged, &[]).unwrap();
    pathspace_render::write_image(&r, &reference, &[]).unwrap();
    // relMSE: the mean over pixels and channels of (x − y)² / (y² + 0.01); luminance: Rec. 709.
    let mut sum = 0.0f64;
    for (p, q) in judged.pixels.iter().zip(&reference.pixels) {
        for c in 0..3 {
            let (x, y) = (p[c] as f64, q[c] as f64);
            sum += (x - y).powi(2) / (y * y + 0.01);
        }
    }
    let rel_mse = sum / 18.0;
    let mean_luminance = |img: &pathspace_render::RgbImage| {
        let total: f64 = (img.pixels.iter())
            .map(|p| 0.212671 * p.x as f64 + 0.715160 * p.y as f64 + 0.072169 * p.z as f64)
            .sum();
        total / img.pixels.len() as f64
    };
    let (li, lr) = (mean_luminance(&judged), mean_luminance(&reference));
    // Printed to 6 digits (JSON) or 4–5 (text), computed in f32: half a unit of the last
    // digit printed, and a few f32 roundings of the value.
    let near = |printed: f64, expected: f64, half_unit: f64| {
        (printed - expected).abs() <= half_unit + 8.0 * f32::EPSILON as f64 * expected.abs()
    };
    let o = compare(&[&a, &r, Path::new("--json")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let num = |k: &str| {
        v[k].as_f64()
            .unwrap_or_else(|| panic!("{k} missing in {v}"))
    };
    assert!(
        near(num("rel_mse"), rel_mse, 5e-7 * rel_mse),
        "relMSE {} vs {rel_mse}",
        v["rel_mse"]
    );
    for (k, expected) in [
        ("mean_luminance", li),
        ("reference_mean_luminance", lr),
        ("luminance_ratio", li / lr),
    ] {
        assert!(near(num(k), expected, 5e-7), "{k} {} vs {expected}", v[k]);
    }
    // The text form: relMSE X  mean luminance LI vs LR (ratio Q).
    let o = compare(&[&a, &r]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let words: Vec<&str> = text.split_whitespace().collect();
    let word = |i: usize| -> f64 {
        words[i]
            .trim_matches(|c| c == '(' || c == ')')
            .parse()
            .unwrap_or_else(|_| panic!("word {i} of {text:?}"))
    };
    assert_eq!(
        (words[0], words[5], words[7]),
        ("relMSE", "vs", "(ratio"),
        "{text}"
    );
    assert!(near(word(1), rel_mse, 5e-5 * rel_mse), "{text}");
    assert!(near(word(4), li, 5e-6) && near(word(6), lr, 5e-6), "{text}");
    assert!(near(word(8), li / lr, 5e-5), "{text}");
    // An image against itself.
    let o = compare(&[&r, &r, Path::new("--json")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["rel_mse"].as_f64(), v["luminance_ratio"].as_f64()),
        (Some(0.0), Some(1.0))
    );
    // A missing file and mismatched sizes: one error line, failure, nothing on stdout.
    let small = dir.join("small.exr");
    pathspace_render::write_image(&small, &rgb_image(2, 3, &[[1.0; 3]; 6]), &[]).unwrap();
    let missing = dir.join("missing.exr");
    for (args, expect) in [
        ([a.as_path(), &missing], "missing.exr"),
        ([missing.as_path(), &r], "missing.exr"),
        (
            [small.as_path(), &r],
            "image is 2x3 but the reference is 3x2",
        ),
    ] {
        let o = compare(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
        assert!(
            err.lines().count() == 1 && err.starts_with("error: ") && err.contains(expect),
            "{args:?}: {err:?} does not name {expect:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// SIGINT once the render has finished an iteration (its first preview is written after the
/// handler is installed), then the image so far is written and the exit status says failure.
#[test]
fn interrupt_writes_the_image_rendered_so_far() {
    // SIGINT, SIGTERM and SIGHUP stop the render and write the image so far; a second signal
    // (here right after the first, while the image is being written) lets the write finish.
    for signals in [
        &["INT"][..],
        &["TERM"],
        &["HUP"],
        &["INT", "INT"],
        &["TERM", "INT"],
    ] {
        let dir = temp_dir(&format!("interrupt-{}", signals.join("-")));
        let (out, preview) = (dir.join("partial.exr"), dir.join("preview.png"));
        let mut child = bin()
            .arg("render")
            .arg(workspace().join("scenes/cornell-box.xml"))
            .args(["--spp", "100000", "--width", "64", "--height", "64", "-q"])
            .arg("--preview")
            .arg(&preview)
            .arg("-o")
            .arg(&out)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Previews are renamed into place after the handler is installed, so the file's
        // existence is the event.
        while !preview.exists() {
            if let Some(status) = child.try_wait().unwrap() {
                panic!("the render ended before its first iteration: {status}");
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        for s in signals {
            let killed = Command::new("kill")
                .args([&format!("-{s}"), &child.id().to_string()])
                .status()
                .unwrap();
            assert!(killed.success());
        }
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(
            o.status.code(),
            Some(1),
            "{signals:?}: an interrupted render reports failure: {err}"
        );
        assert!(
            err.contains("interrupted; wrote the image rendered so far"),
            "{signals:?}: {err}"
        );
        let img = pathspace_render::read_exr(&out, None).unwrap();
        assert!(
            img.mean().min_element() > 0.0,
            "{signals:?}: the partial image has the samples rendered so far"
        );
        // No temporary file is left behind.
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            names.iter().all(|n| !n.ends_with(".tmp")),
            "{signals:?}: {names:?}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn expr_prints_canonical_form_description_states_and_matches() {
    let o = bin()
        .args([
            "expr",
            "L_key_spot  S^T_glass_bunny S^T_glass_bunny D_floor  E",
            "--json",
            "--path",
            "L_key_spot S^T_glass_bunny S^T_glass_bunny D^R_floor E",
            "--scene",
        ])
        .arg(workspace().join("scenes/caustic-box.xml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["canonical"],
        "L_key_spot S^T_glass_bunny S^T_glass_bunny D_floor E"
    );
    assert_eq!(
        v["description"],
        "caustic from Key Spot through Glass Bunny (2 refractions) onto diffuse Floor"
    );
    assert!(v["states"].as_u64().unwrap() > 2);
    assert_eq!(v["matches"], true);
    // The same class in OSL syntax; a path through the sphere instead does not match.
    let o = bin()
        .args([
            "expr",
            "C <R D 'floor'> <T S 'glass_bunny'>{2} 'key_spot'",
            "--syntax",
            "lpe",
            "--json",
            "--path",
            "L_key_spot S^T_glass_sphere S^T_glass_sphere D_floor E",
            "--scene",
        ])
        .arg(workspace().join("scenes/caustic-box.xml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["matches"], false);
}

#[test]
fn expr_errors_name_the_column_and_exit_nonzero() {
    let o = bin().args(["expr", "L S+ D%"]).output().unwrap();
    assert!(!o.status.success());
    assert_eq!(
        stderr(&o).trim(),
        "error: expected a vertex kind (L, E, D, G, S, X) at column 7, found '%'"
    );
    let o = bin()
        .args(["expr", "L D_flor E", "--scene"])
        .arg(workspace().join("scenes/caustic-box.xml"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("unknown object 'flor' at column 5 (did you mean 'floor'?)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn layers_are_written_as_exr_channels_for_every_integrator() {
    let dir = temp_dir("layers");
    for integrator in ["pt", "lt", "sppm", "bdpt"] {
        let out = dir.join(format!("{integrator}.exr"));
        let o = bin()
            .arg("render")
            .arg(workspace().join("scenes/caustic-box.xml"))
            .args([
                "--spp",
                "2",
                "--width",
                "32",
                "--height",
                "24",
                "-q",
                "--integrator",
                integrator,
            ])
            .args([
                "--layer",
                "caustics=L S+ X E",
                "--layer",
                "direct=lpe:C D L",
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        for layer in ["caustics", "direct"] {
            let img = pathspace_render::read_exr(&out, Some(layer)).unwrap();
            assert_eq!((img.width, img.height), (32, 24));
            // (The path tracer cannot find the spot light's caustic: L is a point.)
            if integrator != "pt" || layer == "direct" {
                assert!(
                    img.mean().max_element() > 0.0,
                    "{integrator}: {layer} is empty"
                );
            }
        }
    }
    let o = bin()
        .arg("render")
        .arg(workspace().join("scenes/caustic-box.xml"))
        .args(["--spp", "1", "--layer", "bad=L D_nothing E", "-o"])
        .arg(dir.join("x.exr"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("unknown object 'nothing'"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("x.exr").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn time_limit_stops_every_integrator_and_succeeds() {
    let dir = temp_dir("timelimit");
    for integrator in ["pt", "lt", "sppm", "bdpt"] {
        let out = dir.join(format!("{integrator}.exr"));
        let o = bin()
            .arg("render")
            .arg(workspace().join("scenes/cornell-box.xml"))
            .args([
                "--spp",
                "1000000",
                "--width",
                "32",
                "--height",
                "32",
                "-q",
                "--time-limit",
                "1",
                "--integrator",
                integrator,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        assert!(stderr(&o).contains("time limit reached"), "{}", stderr(&o));
        let img = pathspace_render::read_exr(&out, None).unwrap();
        assert!(img.mean().min_element() > 0.0, "{integrator}: empty image");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn preview_png_is_rewritten_while_rendering_and_left_complete() {
    let dir = temp_dir("preview");
    let (out, preview) = (dir.join("out.exr"), dir.join("preview.png"));
    let o = bin()
        .arg("render")
        .arg(workspace().join("scenes/cornell-box.xml"))
        .args(["--spp", "1000000", "--width", "40", "--height", "30", "-q"])
        .args(["--integrator", "sppm", "--time-limit", "2.5", "--preview"])
        .arg(&preview)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("ms per iteration"), "{}", stderr(&o));
    let png = image::open(&preview)
        .expect("the preview is a PNG")
        .to_rgb8();
    assert_eq!(png.dimensions(), (40, 30));
    // Only the two images are left: previews are replaced atomically.
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["out.exr", "preview.png"]);
    let o = bin()
        .arg("render")
        .arg(workspace().join("scenes/cornell-box.xml"))
        .args(["--spp", "1", "--preview", "p.exr", "-o"])
        .arg(dir.join("x.exr"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--preview writes PNG"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("x.exr").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

fn inspect(args: &[&str]) -> Output {
    bin()
        .arg("inspect")
        .arg(workspace().join("scenes/caustic-box.xml"))
        .args(["--width", "64", "--height", "48", "--iterations", "2"])
        .args(["--photons", "40000", "-q"])
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn inspect_ranks_classes_as_text_and_json_and_writes_a_highlight() {
    let o = inspect(&["--region", "sphere:-0.75,0,0.04,0.12", "--top", "3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let first = text.lines().next().unwrap();
    // Expression first, then a comment with the description and numbers.
    assert!(
        first.starts_with("L_key_spot S^T_glass_bunny") && first.contains("# caustic"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 3);

    let dir = temp_dir("inspect");
    let out = dir.join("highlight.png");
    let o = inspect(&[
        "--region",
        "box:0,0,0.7,0.2,0.05,0.2",
        "--rank",
        "discrimination",
        "--json",
        "--highlight",
        "1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["ranking"], "discrimination");
    let entries = doc["entries"].as_array().unwrap();
    assert!(!entries.is_empty());
    for e in entries {
        for key in [
            "expression",
            "description",
            "flux",
            "share",
            "photons",
            "reliable",
        ] {
            assert!(!e[key].is_null(), "{key} missing in {e}");
        }
        // Every expression parses.
        let check = bin()
            .args(["expr", e["expression"].as_str().unwrap(), "--scene"])
            .arg(workspace().join("scenes/caustic-box.xml"))
            .output()
            .unwrap();
        assert!(check.status.success(), "{}", stderr(&check));
    }
    let png = image::open(&out).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (64, 48));
    // Eye side, and a stroke region across the middle of the image.
    let o = inspect(&[
        "--side",
        "eye",
        "--region",
        "stroke:10,30,50,30;3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["side"], "eye");
    assert!(
        doc["entries"][0]["expression"]
            .as_str()
            .unwrap()
            .ends_with(" E")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_explains_what_it_cannot_answer() {
    for (args, expect) in [
        (
            vec!["--region", "sphere:0,50,0,0.5"],
            "nothing lands in the selection",
        ),
        (
            vec!["--region", "stroke:-500,-500,-400,-500;2"],
            "no eye ray along the stroke hits the scene",
        ),
        (
            vec!["--objects", "key_spot,glass_bunnny"],
            "unknown object 'glass_bunnny'",
        ),
        (vec!["--region", "sphere:1,2,3"], "takes 4 numbers, found 3"),
        (
            vec!["--region", "cone:1,2,3"],
            "expected sphere, box or stroke",
        ),
        (
            vec!["--region", "box:0,0,0,1,x,1"],
            "expected a number, found 'x'",
        ),
        // Objects in the wrong order: the message is about the order, not a region.
        (
            vec!["--objects", "glass_bunny,key_spot"],
            "nothing visits glass_bunny, key_spot in that order",
        ),
        (
            vec!["--region", "stroke:10,10,20,20;2;64x64"],
            "different aspect ratios",
        ),
        (vec!["--region", "stroke:10,10,20,20;2;64by48"], "as WxH"),
    ] {
        let o = inspect(&args);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr(&o).contains(expect), "{args:?}: {}", stderr(&o));
    }
}

/// Largest |a − b| over pixels and channels.
fn max_abs_diff(a: &pathspace_render::RgbImage, b: &pathspace_render::RgbImage) -> f32 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    (a.pixels.iter().zip(&b.pixels))
        .map(|(p, q)| (*p - *q).abs().max_element())
        .fold(0.0, f32::max)
}

#[test]
fn edits_documents_render_and_bad_ones_write_nothing() {
    let dir = temp_dir("edits");
    let base = |integrator: &str| {
        let mut c = bin();
        c.arg("render")
            .arg(workspace().join("scenes/caustic-box.xml"))
            .args([
                "--spp", "2", "--width", "32", "--height", "24", "-q", "--time", "1",
            ])
            .args(["--integrator", integrator]);
        c
    };
    let render = |edits: &Path, out: &Path, integrator: &str| {
        (base(integrator)
            .arg("--edits")
            .arg(edits)
            .arg("-o")
            .arg(out))
        .output()
        .unwrap()
    };
    // The same renders without edits (same seed), and with the colour edit's paths as a layer.
    for integrator in ["pt", "lt", "sppm"] {
        let plain = dir.join(format!("plain-{integrator}.exr"));
        let o = base(integrator).arg("-o").arg(&plain).output().unwrap();
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        let layered = dir.join(format!("layered-{integrator}.exr"));
        let o = (base(integrator).args(["--layer", "caustics=L S+ X E", "-o"]))
            .arg(&layered)
            .output()
            .unwrap();
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
    }
    let read = |name: &str, layer: Option<&str>| {
        pathspace_render::read_exr(&dir.join(name), layer).unwrap()
    };
    let pixels = |name: &str| {
        pathspace_render::ExrFile::read(&dir.join(name))
            .unwrap()
            .channels
    };

    let example = workspace().join("docs/examples/caustic-box.edits.json");
    let o = render(&example, &dir.join("ok.exr"), "sppm");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        max_abs_diff(&read("ok.exr", None), &read("plain-sppm.exr", None)) > 0.0,
        "the example's edits leave the image as it was"
    );
    let bad = dir.join("bad.edits.json");
    std::fs::write(
        &bad,
        r#"{"version": 1, "edits": [{"type": "color", "filter": "L X E", "hue": "warm"}]}"#,
    )
    .unwrap();
    let o = render(&bad, &dir.join("bad.exr"), "sppm");
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("bad.edits.json: edits[0].hue: expected a number"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("bad.exr").exists());
    // Light-side retargets render with the path tracer too (the moved paths by light
    // tracing beside it); the example's eye-side edit is disabled, so also with lt.
    for integrator in ["pt", "lt"] {
        let name = format!("moved-{integrator}.exr");
        let o = render(&example, &dir.join(&name), integrator);
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        let plain = read(&format!("plain-{integrator}.exr"), None);
        assert!(
            max_abs_diff(&read(&name, None), &plain) > 0.0,
            "{integrator}: the example's edits leave the image as it was"
        );
    }
    let eye = dir.join("eye.edits.json");
    std::fs::write(
        &eye,
        r#"{"version": 1, "edits": [{"type": "retarget", "side": "eye", "mode": "all",
            "anchor": [0, 0, 0], "filter": "X S^R_mirror E", "transform": {"rotate": [0, 5, 0]}}]}"#,
    )
    .unwrap();
    let o = render(&eye, &dir.join("eye-lt.exr"), "lt");
    assert!(!o.status.success() && stderr(&o).contains("rendered by the pt or sppm integrators"));
    assert!(!dir.join("eye-lt.exr").exists());
    // Colour edits alone render with every integrator, and change exactly the light of their
    // paths: doubling the red of `L S+ X E` adds that layer's red to the unedited image and
    // leaves green, blue and every pixel without such light as they were.
    let colour = dir.join("colour.edits.json");
    std::fs::write(
        &colour,
        r#"{"version": 1, "edits": [{"type": "color", "filter": "L S+ X E", "scale": [2, 1, 1]}]}"#,
    )
    .unwrap();
    for integrator in ["pt", "lt", "sppm"] {
        let name = format!("colour-{integrator}.exr");
        let o = render(&colour, &dir.join(&name), integrator);
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        let (edited, plain) = (
            read(&name, None),
            read(&format!("plain-{integrator}.exr"), None),
        );
        let layered = format!("layered-{integrator}.exr");
        let (beauty, caustics) = (read(&layered, None), read(&layered, Some("caustics")));
        assert!(
            beauty == plain,
            "{integrator}: a layer changes the beauty pass"
        );
        for (i, ((e, p), l)) in (edited.pixels.iter().zip(&plain.pixels))
            .zip(&caustics.pixels)
            .enumerate()
        {
            let expected = *p + pathspace_math::Rgb::new(l.x, 0.0, 0.0);
            // The edit recolours through luminance and back (y + (c − y)): a few f32
            // roundings of the values involved.
            let rounding = 8.0 * f32::EPSILON * (p.max_element() + 2.0 * l.max_element());
            assert!(
                if *l == pathspace_math::Rgb::ZERO {
                    e == p
                } else {
                    (*e - expected).abs().max_element() <= rounding
                },
                "{integrator}: pixel {i} is {e} with the edit, {p} without, caustic light {l}"
            );
        }
        // The path tracer finds no caustic of the spot light (it is a point).
        let lit = caustics.pixels.iter().filter(|l| l.x > 0.0).count();
        assert!(
            (integrator == "pt") == (lit == 0),
            "{integrator}: {lit} pixels with caustic light"
        );
    }
    // A document whose edits are all disabled, and an empty one, write what `render` without
    // edits writes.
    let disabled = dir.join("disabled.edits.json");
    std::fs::write(
        &disabled,
        r#"{"version": 1, "edits": [
            {"type": "color", "enabled": false, "filter": "L S+ X E", "scale": [2, 1, 1]},
            {"type": "retarget", "enabled": false, "side": "light", "mode": "all",
             "anchor": [0, 0, 0], "filter": "L S+ X", "transform": {"translate": [0.3, 0, 0]}}]}"#,
    )
    .unwrap();
    let empty = dir.join("empty.edits.json");
    std::fs::write(&empty, r#"{"version": 1, "edits": []}"#).unwrap();
    for integrator in ["pt", "lt", "sppm"] {
        for (doc, what) in [(&disabled, "disabled"), (&empty, "empty")] {
            let name = format!("{what}-{integrator}.exr");
            let o = render(doc, &dir.join(&name), integrator);
            assert!(o.status.success(), "{integrator} {what}: {}", stderr(&o));
            assert!(
                // The pixels; the settings attribute names the document.
                pixels(&name) == pixels(&format!("plain-{integrator}.exr")),
                "{integrator}: the {what} document changes the image by up to {}",
                max_abs_diff(
                    &read(&name, None),
                    &read(&format!("plain-{integrator}.exr"), None)
                )
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--frames A..B` renders every frame to its numbered file; a frame rendered alone
/// (`--frame N`) is the same file, and frames differ (own seed, own edit time).
#[test]
fn frame_sequences_render_each_frame_reproducibly() {
    let dir = temp_dir("frames");
    let render = |extra: &[&str], out: &Path| {
        bin()
            .arg("render")
            .arg(workspace().join("scenes/caustic-box.xml"))
            .args(["--spp", "2", "--width", "32", "--height", "24", "-q"])
            .args(["--integrator", "sppm", "--fps", "2", "--edits"])
            .arg(workspace().join("docs/examples/caustic-box.edits.json"))
            .args(extra)
            .arg("-o")
            .arg(out)
            .output()
            .unwrap()
    };
    let o = render(&["--frames", "1..3"], &dir.join("shot_###.exr"));
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<String> = (1..=3).map(|n| format!("shot_{n:03}.exr")).collect();
    for n in &names {
        assert!(dir.join(n).exists(), "{n} missing");
    }
    assert!(!dir.join("shot_000.exr").exists() && !dir.join("shot_004.exr").exists());
    let o = render(&["--frame", "2"], &dir.join("alone.exr"));
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |n: &str| std::fs::read(dir.join(n)).unwrap();
    assert!(
        read("alone.exr") == read(&names[1]),
        "frame 2 alone differs from frame 2 of the sequence"
    );
    assert!(read(&names[0]) != read(&names[1]));
    let o = render(&["--frames", "1..3"], &dir.join("plain.exr"));
    assert!(
        !o.status.success() && stderr(&o).contains("run of '#'"),
        "{}",
        stderr(&o)
    );
    let o = render(&["--frames", "3..1"], &dir.join("x_#.exr"));
    assert!(
        !o.status.success() && stderr(&o).contains("empty"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn expr_matches_the_documented_lpe_with_a_trailing_light_label() {
    // docs/path-notation.md's form: the bare label at the light end is the light.
    let expr = |lpe: &str, path: &str| {
        let o = bin()
            .args([
                "expr", lpe, "--syntax", "lpe", "--json", "--path", path, "--scene",
            ])
            .arg(workspace().join("scenes/caustic-box.xml"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let caustic = "L_key_spot S^T_glass_bunny S^T_glass_bunny D^R_floor E";
    let v = expr("C <R D 'floor'> <T S 'glass_bunny'>{2} 'key_spot'", caustic);
    assert_eq!(v["matches"], true);
    assert_eq!(v["canonical"], "L_key_spot S^T_glass_bunny{2} D^R_floor E");
    assert_eq!(
        v["description"],
        "caustic from Key Spot through Glass Bunny (2 refractions) onto diffuse Floor"
    );
    // The same with the light spelt out, and the label form on a path through the sphere.
    let v = expr(
        "C <R D 'floor'> <T S 'glass_bunny'>{2} <L 'key_spot'>",
        caustic,
    );
    assert_eq!(v["matches"], true);
    let v = expr(
        "C <R D 'floor'> <T S 'glass_bunny'>{2} 'key_spot'",
        "L_key_spot S^T_glass_sphere S^T_glass_sphere D^R_floor E",
    );
    assert_eq!(v["matches"], false);
}

#[test]
fn expr_errors_say_that_lpe_labels_are_quoted() {
    let o = bin()
        .args(["expr", "C <R D floor> L", "--syntax", "lpe", "--scene"])
        .arg(workspace().join("scenes/caustic-box.xml"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_eq!(
        stderr(&o).trim(),
        "error: object names in LPEs are written in single quotes: 'floor' (column 8, found floor)"
    );
}

/// A stroke drawn on a picture of another size (`;WxH`) selects the same geometry as the same
/// stroke in the render's own pixel coordinates.
#[test]
fn strokes_carry_the_size_of_the_picture_they_were_drawn_on() {
    let own = inspect(&["--region", "stroke:12,37,17,39;1", "--json"]);
    let drawn = inspect(&["--region", "stroke:96,296,136,312;8;512x384", "--json"]);
    assert!(
        own.status.success() && drawn.status.success(),
        "{}",
        stderr(&drawn)
    );
    let entries = |o: &Output| {
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["entries"].clone()
    };
    assert_eq!(entries(&own), entries(&drawn));
}

/// Discrimination ranking prints the key it sorts by (the ratio shrunk by its uncertainty), and
/// the entries are in its order among the reliable ones.
#[test]
fn discrimination_ranking_prints_its_sort_key_in_order() {
    let o = inspect(&[
        "--region",
        "sphere:-0.75,0,0.04,0.12",
        "--rank",
        "discrimination",
        "--top",
        "6",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let scores: Vec<f64> = text
        .lines()
        .filter(|l| !l.ends_with("unreliable"))
        .map(|l| {
            let s = l
                .split("discrimination score ")
                .nth(1)
                .expect("score printed");
            s.split(' ').next().unwrap().parse().unwrap()
        })
        .collect();
    assert!(scores.len() >= 2, "{text}");
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{scores:?}");
}

/// Frame arguments need an edit document, times must be finite, and a retarget the chosen
/// integrator cannot render is warned about (the bundled example's spot caustic under `pt`).
#[test]
fn edit_arguments_are_checked_and_unreachable_edits_warned_about() {
    let scene = workspace().join("scenes/caustic-box.xml");
    let dir = temp_dir("edit-args");
    let out = dir.join("x.png");
    for args in [
        vec!["--frame", "1", "--frames", "1..2"],
        vec![
            "--time",
            "nan",
            "--edits",
            "docs/examples/caustic-box.edits.json",
        ],
    ] {
        let o = bin()
            .current_dir(workspace())
            .arg("render")
            .arg(&scene)
            .args(&args)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!out.exists());
    }
    let render = |integrator: &str| {
        bin()
            .current_dir(workspace())
            .arg("render")
            .arg(&scene)
            .args(["--edits", "docs/examples/caustic-box.edits.json"])
            .args([
                "--integrator",
                integrator,
                "--spp",
                "1",
                "--width",
                "32",
                "--height",
                "24",
            ])
            .args(["-q", "-o"])
            .arg(&out)
            .output()
            .unwrap()
    };
    let pt = render("pt");
    assert!(pt.status.success(), "{}", stderr(&pt));
    assert!(
        stderr(&pt).contains(
            "warning: edit 'move the bunny's caustic' selects transport that pt cannot render"
        ),
        "{}",
        stderr(&pt)
    );
    let sppm = render("sppm");
    assert!(
        sppm.status.success() && !stderr(&sppm).contains("warning"),
        "{}",
        stderr(&sppm)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_bundles_go_from_the_spot_through_the_bunny_to_the_floor() {
    let dir = temp_dir("bundles");
    let json_out = dir.join("bundles.json");
    let (c, r) = ([-0.75f32, 0.0, 0.04], 0.12f32);
    let region = format!("sphere:{},{},{},{r}", c[0], c[1], c[2]);
    let o = inspect(&[
        "--region",
        &region,
        "--top",
        "1",
        "--bundles",
        json_out.to_str().unwrap(),
        "--bundle-count",
        "300",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_out).unwrap()).unwrap();
    let names: Vec<&str> = doc["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    let id = |n: &str| names.iter().position(|x| *x == n).unwrap() as u64;
    let curves = doc["curves"].as_array().unwrap();
    assert!(curves.len() > 20, "{} curves", curves.len());
    let point = |v: &serde_json::Value| -> [f32; 3] {
        let a = v.as_array().unwrap();
        [0, 1, 2].map(|k| a[k].as_f64().unwrap() as f32)
    };
    let dist = |a: [f32; 3], b: [f32; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let (mut first, mut last) = (0, 0);
    for curve in curves {
        let objects = curve["objects"].as_array().unwrap();
        assert_eq!(curve["class"], 0);
        assert_eq!(objects[0], id("key_spot"), "{curve}");
        assert_eq!(objects[1], id("glass_bunny"), "{curve}");
        let points = curve["points"].as_array().unwrap();
        let seg = curve["segment"].as_u64().unwrap() as usize;
        if seg == 0 {
            // Leaving the spot light, at its position.
            first += 1;
            assert!(dist(point(&points[0]), [0.1, 2.9, 0.9]) < 1e-3, "{curve}");
        }
        if seg == objects.len() - 2 {
            // Landing in the region, on the floor.
            last += 1;
            let end = point(points.last().unwrap());
            assert!(dist(end, c) <= r * 1.001 && end[1].abs() < 1e-3, "{curve}");
        }
    }
    assert!(
        first > 0 && last > 0,
        "{first} first and {last} last segments"
    );

    // The same bundles drawn over the image: a picture of the render's size.
    let png = dir.join("bundles.png");
    let o = inspect(&[
        "--region",
        &region,
        "--top",
        "1",
        "--bundles",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
    let o = inspect(&["--region", &region, "--bundles", "x.txt"]);
    assert!(!o.status.success() && stderr(&o).contains("--bundles writes"));
}

#[test]
fn bdpt_warns_about_edits_of_a_directional_lights_caustic() {
    // Lights at infinity start no BDPT light sub-paths: a retarget of a directional light's or
    // the environment's caustic under glass reaches transport bdpt cannot render (sppm can).
    let dir = temp_dir("bdpt-directional");
    let scene = dir.join("scene.xml");
    std::fs::write(
        &scene,
        r#"<scene version="3.0.0">
<sensor type="perspective"><transform name="to_world"><lookat origin="0, 3, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
<film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="12"/></film></sensor>
<shape type="rectangle" id="floor"><transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform><bsdf type="diffuse"/></shape>
<shape type="sphere" id="ball"><point name="center" x="0" y="0.6" z="0"/><float name="radius" value="0.5"/><bsdf type="dielectric"/></shape>
<emitter type="directional" id="sun"><vector name="direction" x="0" y="-1" z="0.2"/><rgb name="irradiance" value="2"/></emitter>
<emitter type="constant" id="sky"><rgb name="radiance" value="0.1"/></emitter>
</scene>"#,
    )
    .unwrap();
    let edits = dir.join("scene.edits.json");
    std::fs::write(
        &edits,
        r#"{"version": 1, "regions": {"P": {"type": "sphere", "center": [0, 0, 0], "radius": 0.4}},
"edits": [{"name": "move the sun's caustic", "type": "retarget", "filter": "L_sun S+ X_floor@P", "region": "P", "transform": {"translate": [0.5, 0, 0]}},
{"name": "move the sky's caustic", "type": "retarget", "filter": "L_sky S+ X_floor@P", "region": "P", "transform": {"translate": [0.5, 0, 0]}}]}"#,
    )
    .unwrap();
    let render = |integrator: &str| {
        bin()
            .arg("render")
            .arg(&scene)
            .arg("--edits")
            .arg(&edits)
            .args(["--integrator", integrator, "--spp", "1", "-q", "-o"])
            .arg(dir.join(format!("{integrator}.png")))
            .output()
            .unwrap()
    };
    let bdpt = render("bdpt");
    assert!(bdpt.status.success(), "{}", stderr(&bdpt));
    for light in ["sun", "sky"] {
        assert!(
            stderr(&bdpt).contains(&format!(
                "warning: edit 'move the {light}'s caustic' selects transport that bdpt cannot render"
            )),
            "{}",
            stderr(&bdpt)
        );
    }
    let sppm = render("sppm");
    assert!(
        sppm.status.success() && !stderr(&sppm).contains("warning"),
        "{}",
        stderr(&sppm)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An animated glTF renders without --edits: frame N of `--frames` is byte for byte frame N
/// alone, and the static file posed at frame N's time rendered as frame N; frames differ.
#[test]
fn animated_gltf_frames_equal_their_static_poses() {
    let dir = temp_dir("gltf-frames");
    let scene = workspace().join("scenes/gltf/pieces.gltf");
    let render = |scene: &Path, extra: &[&str], out: &Path| {
        bin()
            .arg("render")
            .arg(scene)
            .args([
                "--spp", "2", "--width", "24", "--height", "24", "-q", "--fps", "4",
            ])
            .args(extra)
            .arg("-o")
            .arg(out)
            .output()
            .unwrap()
    };
    let o = render(&scene, &["--frames", "0..2"], &dir.join("p_#.exr"));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = render(&scene, &["--frame", "1"], &dir.join("alone.exr"));
    assert!(o.status.success(), "{}", stderr(&o));
    let rig = pathspace_scene::io::load_gltf_rig(&scene, &Default::default()).unwrap();
    let posed =
        pathspace_scene::io::bake_gltf(&std::fs::read(&scene).unwrap(), &rig, 0.25).unwrap();
    std::fs::write(dir.join("posed.gltf"), posed).unwrap();
    std::fs::copy(
        workspace().join("scenes/gltf/pieces.bin"),
        dir.join("pieces.bin"),
    )
    .unwrap();
    let o = render(
        &dir.join("posed.gltf"),
        &["--frame", "1"],
        &dir.join("posed.exr"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |n: &str| std::fs::read(dir.join(n)).unwrap();
    assert!(
        read("alone.exr") == read("p_1.exr"),
        "frame 1 alone differs from the sequence's"
    );
    // The posed file is another scene file, which the EXR's settings attribute names: compare
    // the pixels, bit for bit.
    let pixels = |n: &str| {
        let img = pathspace_render::read_exr(&dir.join(n), None).unwrap();
        img.pixels
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert!(
        pixels("posed.exr") == pixels("p_1.exr"),
        "the static pose of frame 1 differs"
    );
    assert!(read("p_0.exr") != read("p_1.exr") && read("p_1.exr") != read("p_2.exr"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A glTF file whose buffer is missing fails with one line naming the file and the buffer.
#[test]
fn broken_gltf_is_one_error_line() {
    let dir = temp_dir("gltf-broken");
    std::fs::copy(
        workspace().join("scenes/gltf/cornell-box.gltf"),
        dir.join("c.gltf"),
    )
    .unwrap();
    let out = dir.join("out.png");
    let o = bin()
        .arg("render")
        .arg(dir.join("c.gltf"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("c.gltf") && err.contains("cornell-box.bin") && err.contains("buffer 0"),
        "{err}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
