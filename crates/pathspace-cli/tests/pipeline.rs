//! The pipeline features of `pathspace render`: compositing-ready EXR files (coverage alpha,
//! layer names), `--pixel-bounds` tiles that `merge` joins bit for bit, frame lists and the
//! Slurm array script, `openjd_progress` lines, and the tev live view (a loopback server here).

use pathspace_render::ExrFile;
use std::io::Read;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pathspace"))
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pathspace-pipe-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run(cmd: &mut Command) -> Output {
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

/// A small render of the Cornell box with two layers.
fn cornell(extra: &[&str], out: &Path) -> Command {
    let mut c = bin();
    c.arg("render")
        .arg(workspace().join("scenes/cornell-box.xml"))
        .args(["--spp", "3", "--width", "40", "--height", "30"])
        .args(["--layer", "direct=L D E", "--layer", "indirect=L D D+ E"])
        .args(extra)
        .arg("-o")
        .arg(out);
    c
}

/// A diffuse sphere under a point light against a black background: covered pixels in the
/// middle, empty corners, partly covered pixels on the silhouette.
const SPHERE: &str = r#"<scene version="3.0.0">
  <sensor type="perspective">
    <float name="fov" value="30"/>
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="24"/></film>
  </sensor>
  <shape type="sphere"><float name="radius" value="0.8"/><bsdf type="diffuse"/></shape>
  <emitter type="point"><point name="position" value="0,3,5"/><rgb name="intensity" value="20"/></emitter>
</scene>"#;

/// Alpha is the coverage of the primary hits: 1 inside the sphere, 0 in the corners (where
/// the beauty is 0 too), fractions only on the silhouette; every integrator writes it.
#[test]
fn alpha_is_the_coverage_of_primary_hits_in_every_integrator() {
    let dir = temp_dir("alpha");
    let scene = dir.join("sphere.xml");
    std::fs::write(&scene, SPHERE).unwrap();
    for integrator in ["pt", "lt", "sppm", "bdpt"] {
        let out = dir.join(format!("{integrator}.exr"));
        run(bin()
            .arg("render")
            .arg(&scene)
            .args(["--spp", "8", "-q", "--integrator", integrator, "-o"])
            .arg(&out));
        let f = ExrFile::read(&out).unwrap();
        let a = f.channel("A").unwrap().samples.to_f32();
        let r = f.channel("R").unwrap().samples.to_f32();
        let at = |x: usize, y: usize| a[y * 24 + x];
        assert_eq!(at(12, 12), 1.0, "{integrator}: centre");
        for (x, y) in [(0, 0), (23, 0), (0, 23), (23, 23)] {
            assert_eq!(at(x, y), 0.0, "{integrator}: corner {x},{y}");
            assert_eq!(r[y * 24 + x], 0.0, "{integrator}: background beauty");
        }
        let partial = a.iter().filter(|&&v| v > 0.0 && v < 1.0).count();
        assert!(partial > 8, "{integrator}: {partial} silhouette pixels");
        assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The EXR's channels, attributes and options; `--half` and each compression read back.
#[test]
fn exr_files_carry_rgba_layers_and_settings() {
    let dir = temp_dir("exr");
    let full = dir.join("full.exr");
    run(cornell(&["-q"], &full).args(["--seed", "3"]));
    let f = ExrFile::read(&full).unwrap();
    let names: Vec<&str> = f.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "A",
            "B",
            "G",
            "R",
            "direct.A",
            "direct.B",
            "direct.G",
            "direct.R",
            "indirect.A",
            "indirect.B",
            "indirect.G",
            "indirect.R"
        ]
    );
    assert_eq!(f.attribute("pathspace/layer/indirect"), Some("L D D+ E"));
    let settings = f.attribute("pathspace/settings").unwrap();
    assert!(
        settings.contains("integrator=pt") && settings.contains("seed=3"),
        "{settings}"
    );
    assert_eq!(f.compression, pathspace_render::ExrCompression::Zip);
    for (c, want) in [
        ("piz", pathspace_render::ExrCompression::Piz),
        ("none", pathspace_render::ExrCompression::None),
        ("dwaa", pathspace_render::ExrCompression::Dwaa),
    ] {
        let out = dir.join(format!("{c}.exr"));
        run(cornell(&["-q", "--half", "--exr-compression", c], &out).args(["--seed", "3"]));
        let g = ExrFile::read(&out).unwrap();
        assert_eq!(g.compression, want);
        assert!(matches!(
            g.channel("R").unwrap().samples,
            pathspace_render::exr_file::ExrSamples::F16(_)
        ));
        if want.lossless() {
            // Half samples of the same render: the float file rounded to half.
            let a = f.channel("direct.G").unwrap().samples.to_f32();
            let b = g.channel("direct.G").unwrap().samples.to_f32();
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(pathspace_render::exr_file::f16_round(*x), *y);
            }
        }
    }
    // Names Nuke would mangle or reserves are refused before rendering.
    for bad in ["2nd", "my-layer", "rgba", "depth"] {
        let o = cornell(
            &["-q", "--layer", &format!("{bad}=L D E")],
            &dir.join("x.exr"),
        )
        .output()
        .unwrap();
        assert!(
            !o.status.success() && stderr(&o).contains(bad),
            "{}",
            stderr(&o)
        );
        assert!(!dir.join("x.exr").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Tiles of `--pixel-bounds`, merged, are byte for byte the full render: for the path tracer
/// (which samples only the tile) and for BDPT (which renders the whole frame for its splats).
#[test]
fn merged_pixel_bounds_tiles_are_the_full_render_bit_for_bit() {
    let dir = temp_dir("tiles");
    for integrator in ["pt", "bdpt"] {
        let full = dir.join(format!("{integrator}-full.exr"));
        run(&mut cornell(&["-q", "--integrator", integrator], &full));
        // Uneven tiles, not aligned with the film's 16-pixel tiles.
        let bounds = ["0,0,17,11", "17,0,40,11", "0,11,40,30"];
        let mut tiles = vec![];
        for (k, b) in bounds.iter().enumerate() {
            let t = dir.join(format!("{integrator}-tile{k}.exr"));
            run(&mut cornell(
                &["-q", "--integrator", integrator, "--pixel-bounds", b],
                &t,
            ));
            let f = ExrFile::read(&t).unwrap();
            assert_eq!(f.display, (40, 30));
            assert_eq!(f.window.to_string(), *b);
            tiles.push(t);
        }
        let merged = dir.join(format!("{integrator}-merged.exr"));
        run(bin().arg("merge").arg(&merged).args(&tiles));
        assert!(
            std::fs::read(&merged).unwrap() == std::fs::read(&full).unwrap(),
            "{integrator}: merged tiles differ from the full render"
        );
        // Missing and overlapping tiles are errors.
        let o = bin()
            .arg("merge")
            .arg(dir.join("m.exr"))
            .args(&tiles[..2])
            .output()
            .unwrap();
        assert!(
            !o.status.success() && stderr(&o).contains("in no tile"),
            "{}",
            stderr(&o)
        );
        let o = bin()
            .arg("merge")
            .arg(dir.join("m.exr"))
            .args(&tiles)
            .arg(&tiles[0])
            .output()
            .unwrap();
        assert!(
            !o.status.success() && stderr(&o).contains("overlap"),
            "{}",
            stderr(&o)
        );
    }
    let o = cornell(&["-q", "--pixel-bounds", "0,0,41,30"], &dir.join("x.exr"))
        .output()
        .unwrap();
    assert!(
        !o.status.success() && stderr(&o).contains("not inside"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn sequence(extra: &[&str], out: &Path) -> Command {
    let mut c = bin();
    c.arg("render")
        .arg(workspace().join("scenes/cornell-box.xml"))
        .args([
            "--spp", "2", "--width", "24", "--height", "18", "--fps", "2", "--edits",
        ])
        .arg(workspace().join("docs/examples/cornell-box.edits.json"))
        .args(extra)
        .arg("-o")
        .arg(out);
    c
}

/// OpenJD range expressions render exactly the frames of `A..B` they name, and the Slurm
/// array script renders one chunk per task id: together, the files of one `--frames 1..4` run.
#[test]
fn frame_lists_and_the_slurm_array_script_render_the_same_files() {
    let dir = temp_dir("seq");
    let o = run(&mut sequence(
        &["--frames", "1..4"],
        &dir.join("all_####.exr"),
    ));
    // Not a terminal: progress as openjd lines, increasing, ending at 100.
    let err = stderr(&o);
    let pct: Vec<u32> = (err.lines())
        .filter_map(|l| l.strip_prefix("openjd_progress: "))
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(pct.windows(2).all(|w| w[0] < w[1]), "{pct:?}");
    assert_eq!(pct.last(), Some(&100), "{err}");
    assert!(err.contains("openjd_status: frame 3: "), "{err}");
    run(&mut sequence(
        &["-q", "--frames", "1,3-4:1"],
        &dir.join("list_####.exr"),
    ));
    assert!(!dir.join("list_0002.exr").exists());
    let read = |n: String| std::fs::read(dir.join(n)).unwrap();
    for n in [1, 3, 4] {
        assert!(
            read(format!("all_{n:04}.exr")) == read(format!("list_{n:04}.exr")),
            "frame {n}"
        );
    }
    // Two array tasks of chunk 3 over frames 1-4.
    for task in ["0", "1"] {
        run(Command::new("bash")
            .arg(workspace().join("farm/slurm/pathspace-array.sh"))
            .env("SLURM_ARRAY_TASK_ID", task)
            .env("PATHSPACE", env!("CARGO_BIN_EXE_pathspace"))
            .env("SCENE", workspace().join("scenes/cornell-box.xml"))
            .env(
                "EDITS",
                workspace().join("docs/examples/cornell-box.edits.json"),
            )
            .env("FRAMES", "1-4")
            .env("CHUNK", "3")
            .env("OUTPUT", dir.join("slurm_####.exr"))
            .env(
                "PATHSPACE_ARGS",
                "--spp 2 --width 24 --height 18 --fps 2 -q",
            ));
    }
    for n in 1..=4 {
        assert!(
            read(format!("all_{n:04}.exr")) == read(format!("slurm_{n:04}.exr")),
            "frame {n}"
        );
    }
    // A task id past the last chunk is an error, and renders nothing.
    let o = Command::new("bash")
        .arg(workspace().join("farm/slurm/pathspace-array.sh"))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("PATHSPACE", env!("CARGO_BIN_EXE_pathspace"))
        .env("SCENE", workspace().join("scenes/cornell-box.xml"))
        .env("FRAMES", "1-4")
        .env("CHUNK", "3")
        .env("OUTPUT", dir.join("late_####.exr"))
        .output()
        .unwrap();
    assert!(
        !o.status.success() && stderr(&o).contains("no chunk"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A decoded tev packet stream: the image created and its channels as last updated.
#[derive(Default)]
struct TevImage {
    name: String,
    width: usize,
    height: usize,
    channels: Vec<String>,
    planes: Vec<Vec<f32>>,
    updates: usize,
}

fn decode_tev(bytes: &[u8]) -> TevImage {
    let mut img = TevImage::default();
    let mut at = 0;
    while at < bytes.len() {
        let len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let p = &bytes[at..at + len];
        at += len;
        let mut i = 5;
        let text = |i: &mut usize| {
            let n = p[*i..].iter().position(|&b| b == 0).unwrap();
            let s = String::from_utf8(p[*i..*i + n].to_vec()).unwrap();
            *i += n + 1;
            s
        };
        let int = |i: &mut usize| {
            let v = i32::from_le_bytes(p[*i..*i + 4].try_into().unwrap());
            *i += 4;
            v as usize
        };
        let grab = p[i] == 1;
        i += 1;
        match p[4] {
            4 => {
                assert!(grab);
                img.name = text(&mut i);
                img.width = int(&mut i);
                img.height = int(&mut i);
                let n = int(&mut i);
                img.channels = (0..n).map(|_| text(&mut i)).collect();
                img.planes = vec![vec![f32::NAN; img.width * img.height]; n];
            }
            6 => {
                assert_eq!(text(&mut i), img.name);
                let n = int(&mut i);
                let names: Vec<String> = (0..n).map(|_| text(&mut i)).collect();
                let (x, y, w, h) = (int(&mut i), int(&mut i), int(&mut i), int(&mut i));
                let long = |i: &mut usize| {
                    let v = i64::from_le_bytes(p[*i..*i + 8].try_into().unwrap());
                    *i += 8;
                    v as usize
                };
                let offsets: Vec<usize> = (0..n).map(|_| long(&mut i)).collect();
                let strides: Vec<usize> = (0..n).map(|_| long(&mut i)).collect();
                let data: Vec<f32> = p[i..]
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                    .collect();
                for (c, name) in names.iter().enumerate() {
                    let k = img.channels.iter().position(|n| n == name).unwrap();
                    for py in 0..h {
                        for px in 0..w {
                            let v = data[offsets[c] + (py * w + px) * strides[c]];
                            img.planes[k][(y + py) * img.width + x + px] = v;
                        }
                    }
                }
                img.updates += 1;
            }
            t => panic!("unexpected packet type {t}"),
        }
    }
    img
}

/// `--display-server` streams every channel to tev; the last pixels it sent are the EXR's.
#[test]
fn the_tev_stream_ends_with_the_written_pixels() {
    let dir = temp_dir("tev");
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let server = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.set_read_timeout(Some(std::time::Duration::from_secs(120)))
            .unwrap();
        let mut bytes = vec![];
        s.read_to_end(&mut bytes).unwrap();
        bytes
    });
    let out = dir.join("live.exr");
    // 70 pixels wide: two tev tiles across, the second partial.
    run(bin()
        .arg("render")
        .arg(workspace().join("scenes/cornell-box.xml"))
        .args(["--spp", "4", "--width", "70", "--height", "20", "-q"])
        .args([
            "--layer",
            "direct=L D E",
            "--display-server",
            &address,
            "-o",
        ])
        .arg(&out));
    let tev = decode_tev(&server.join().unwrap());
    assert_eq!(
        (tev.name.as_str(), tev.width, tev.height),
        ("live.exr", 70, 20)
    );
    assert!(tev.updates >= 2, "{} updates", tev.updates);
    let f = ExrFile::read(&out).unwrap();
    let mut names: Vec<&str> = tev.channels.iter().map(|s| s.as_str()).collect();
    names.sort();
    let exr: Vec<&str> = f.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, exr);
    for (name, plane) in tev.channels.iter().zip(&tev.planes) {
        let want = f.channel(name).unwrap().samples.to_f32();
        assert!(
            plane
                .iter()
                .zip(&want)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "channel {name} differs from the EXR"
        );
    }
    // No server: a warning, and the render goes on.
    let closed = TcpListener::bind("127.0.0.1:0").unwrap();
    let gone = closed.local_addr().unwrap().to_string();
    drop(closed);
    let o = run(bin()
        .arg("render")
        .arg(workspace().join("scenes/cornell-box.xml"))
        .args(["--spp", "1", "--width", "8", "--height", "8", "-q"])
        .args(["--display-server", &gone, "-o"])
        .arg(dir.join("alone.exr")));
    assert!(
        stderr(&o).contains("rendering without it"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
