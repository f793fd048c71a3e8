//! The bad-input suite: every case in `tests/bad_input/` runs the `pathspace` binary and must
//! end with its expected exit code and error, never a panic, never a NaN, infinite or negative
//! pixel, never a file left behind.
//!
//! Cases are data: each `*.xml` scene whose first line is `<?pathspace-case N | ARGUMENTS |
//! ERROR ?>` is rendered with those arguments (8 x 8 pixels); each line `N | ARGUMENTS | ERROR` of
//! `cases.txt` is a command line (`@NAME` = a file of the folder, `OUT` = the output image).
//! A few cases need files made at run time (deep nesting, an output that is an input); they
//! are [`generated_cases`].

use std::path::{Path, PathBuf};
use std::process::Command;

fn folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pathspace-bad-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One case: what to run and what must come of it.
struct Case {
    name: String,
    exit: i32,
    args: Vec<String>,
    error: String,
}

/// Split at whitespace outside double quotes (which are removed).
fn split_args(s: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (vec![], String::new(), false);
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            c if c.is_whitespace() && !quoted => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            c => cur.push(c),
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// `N | ARGUMENTS | ERROR`, arguments split at spaces, `@NAME` made a path in `dir`.
fn parse_case(name: String, line: &str, dir: &Path) -> Case {
    let parts: Vec<&str> = line.splitn(3, '|').map(str::trim).collect();
    let [exit, args, error] = parts[..] else {
        panic!("{name}: expected 'EXIT | ARGUMENTS | ERROR', found {line:?}");
    };
    let args = split_args(args)
        .into_iter()
        .map(|a| match a.strip_prefix('@') {
            Some(f) => dir.join(f).to_string_lossy().into_owned(),
            None => a,
        })
        .collect();
    Case {
        name,
        exit: exit
            .parse()
            .unwrap_or_else(|_| panic!("{line:?}: bad exit code")),
        args,
        error: error.to_string(),
    }
}

/// Every case of the folder: its scenes, then the lines of `cases.txt`.
fn folder_cases() -> Vec<Case> {
    let dir = folder();
    let mut cases = vec![];
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    scenes.sort();
    for scene in scenes {
        let text = std::fs::read_to_string(&scene).unwrap();
        let Some(head) = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("<?pathspace-case "))
            .and_then(|l| l.strip_suffix("?>"))
        else {
            continue;
        };
        let name = scene.file_name().unwrap().to_string_lossy().into_owned();
        let mut case = parse_case(name, head, &dir);
        let mut args = vec!["render".to_string(), scene.to_string_lossy().into_owned()];
        args.append(&mut case.args);
        args.extend(["-o", "OUT"].map(String::from));
        case.args = args;
        cases.push(case);
    }
    let table = std::fs::read_to_string(dir.join("cases.txt")).unwrap();
    for (i, line) in table.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        cases.push(parse_case(format!("cases.txt:{}", i + 1), line, &dir));
    }
    cases
}

/// Cases whose files are made here: too big to commit, or outputs that must not touch the
/// committed files.
fn generated_cases(dir: &Path) -> Vec<Case> {
    let base = std::fs::read_to_string(folder().join("base.xml")).unwrap();
    let n = 30_000;
    let deep = base.replace(
        "</scene>",
        &format!(
            "{}<bsdf type=\"diffuse\"/>{}</scene>",
            "<bsdf type=\"twosided\">".repeat(n),
            "</bsdf>".repeat(n)
        ),
    );
    std::fs::write(dir.join("deep.xml"), deep).unwrap();
    let generic = base.replace(
        "</scene>",
        &format!("{}{}</scene>", "<a>".repeat(n), "</a>".repeat(n)),
    );
    std::fs::write(dir.join("deep-unknown.xml"), generic).unwrap();
    // A texture the scene reads, an edit document, and the scene: none may be an output.
    image::save_buffer(
        dir.join("input.png"),
        &[200; 12],
        2,
        2,
        image::ColorType::Rgb8,
    )
    .unwrap();
    let textured = base.replace(
        r#"<bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.7"/></bsdf>"#,
        r#"<bsdf type="diffuse" id="white"><texture type="bitmap" name="reflectance"><string name="filename" value="input.png"/></texture></bsdf>"#,
    );
    assert_ne!(textured, base);
    std::fs::write(dir.join("textured.xml"), textured).unwrap();
    std::fs::write(dir.join("edits.png"), r#"{"version": 1, "edits": []}"#).unwrap();
    std::fs::copy(folder().join("base.xml"), dir.join("scene.xml")).unwrap();
    let lines = [
        "1 | render @deep.xml -o OUT | nested more than 64 deep",
        "1 | info @deep.xml | nested more than 64 deep",
        "1 | info @deep-unknown.xml | nested more than 64 deep",
        "0 | render @textured.xml -o OUT | ",
        "1 | render @textured.xml -o @input.png | is an input of this render",
        "1 | render @textured.xml --preview @input.png -o OUT | is an input of this render",
        "1 | render @scene.xml --edits @edits.png -o @edits.png | is an input of this render",
        "1 | render @scene.xml --preview @scene.xml -o OUT | is an input of this render",
        "1 | render @scene.xml -o @same.png --preview @same.png | name the same file",
    ];
    (lines.iter().enumerate())
        .map(|(i, l)| parse_case(format!("generated case {}", i + 1), l, dir))
        .collect()
}

/// Every value of every channel of an EXR is finite and ≥ 0.
fn check_clean_exr(name: &str, path: &Path) -> Result<(), String> {
    let img = pathspace_render::read_exr(path, None).map_err(|e| format!("{name}: {e}"))?;
    match img
        .pixels
        .iter()
        .find(|p| !(p.is_finite() && p.min_element() >= 0.0))
    {
        Some(p) => Err(format!("{name}: pixel {p} in {}", path.display())),
        None => Ok(()),
    }
}

/// Names of files a process left in `dir` that look temporary.
fn temp_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".tmp"))
                .collect()
        })
        .unwrap_or_default()
}

fn run_case(case: &Case, out_dir: &Path) -> Result<(), String> {
    let out = out_dir.join("out.exr");
    let _ = std::fs::remove_file(&out);
    let args: Vec<String> = (case.args.iter())
        .map(|a| {
            if a == "OUT" {
                out.to_string_lossy().into_owned()
            } else {
                a.clone()
            }
        })
        .collect();
    // No --quiet: the progress bar only draws on a terminal.
    let o = Command::new(env!("CARGO_BIN_EXE_pathspace"))
        .args(&args)
        .output()
        .map_err(|e| e.to_string())?;
    let err = String::from_utf8_lossy(&o.stderr);
    let code = o.status.code();
    let name = &case.name;
    if code == Some(101) || err.contains("panicked") || code.is_none() {
        return Err(format!("{name}: crashed ({code:?}): {err}"));
    }
    if code != Some(case.exit) {
        return Err(format!(
            "{name}: exit {code:?}, expected {}: {err}",
            case.exit
        ));
    }
    if !err.contains(&case.error) {
        return Err(format!("{name}: stderr {err:?} lacks {:?}", case.error));
    }
    if case.exit == 0 {
        if err.contains("invalid samples dropped") {
            return Err(format!(
                "{name}: valid input made non-finite samples: {err}"
            ));
        }
        if out.exists() {
            check_clean_exr(name, &out)?;
        }
    } else {
        if err.lines().filter(|l| l.starts_with("error")).count() != 1 {
            return Err(format!("{name}: expected one error line: {err}"));
        }
        if out.exists() {
            return Err(format!("{name}: a failed command wrote {}", out.display()));
        }
    }
    for dir in [out_dir, &folder()] {
        let left = temp_files(dir);
        if !left.is_empty() {
            return Err(format!("{name}: left {left:?} in {}", dir.display()));
        }
    }
    Ok(())
}

#[test]
fn every_bad_input_ends_in_its_error_and_no_case_panics_or_leaves_files() {
    let out_dir = temp_dir("out");
    let gen_dir = temp_dir("generated");
    let cases: Vec<Case> = folder_cases()
        .into_iter()
        .chain(generated_cases(&gen_dir))
        .collect();
    assert!(cases.len() > 60, "{} cases", cases.len());
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|c| run_case(c, &out_dir).err())
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    // The inputs named as outputs are untouched.
    let texture = image::open(gen_dir.join("input.png")).unwrap().to_rgb8();
    assert_eq!(texture.as_raw(), &[200; 12]);
    let edits = std::fs::read_to_string(gen_dir.join("edits.png")).unwrap();
    assert_eq!(edits, r#"{"version": 1, "edits": []}"#);
    std::fs::remove_dir_all(&out_dir).unwrap();
    std::fs::remove_dir_all(&gen_dir).unwrap();
}

#[test]
fn signals_after_the_time_limit_and_during_the_write_keep_the_image() {
    // Whenever they land (rendering, after --time-limit stopped it, during the write), SIGINT,
    // SIGTERM and SIGHUP let the image so far be written whole: the assertions hold for any
    // timing.
    let dir = temp_dir("signals");
    for (k, signal) in ["INT", "TERM", "HUP"].iter().enumerate() {
        let out = dir.join(format!("out{k}.exr"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_pathspace"))
            .arg("render")
            .arg(folder().join("base.xml"))
            .args(["--width", "512", "--height", "512", "--spp", "100000"])
            .args(["--time-limit", "0.3", "--layer", "a=lpe:C.*L", "-o"])
            .arg(&out)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(250));
        while child.try_wait().unwrap().is_none() {
            let _ = Command::new("kill")
                .args([&format!("-{signal}"), &child.id().to_string()])
                .status();
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "SIG{signal}: {:?} {err}",
            o.status
        );
        assert!(!err.contains("panicked"), "SIG{signal}: {err}");
        let img = pathspace_render::read_exr(&out, Some("a"))
            .unwrap_or_else(|e| panic!("SIG{signal}: {e}: {err}"));
        assert_eq!((img.width, img.height), (512, 512));
        assert!(
            temp_files(&dir).is_empty(),
            "SIG{signal}: {:?}",
            temp_files(&dir)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
