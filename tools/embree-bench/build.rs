//! Link the system's libembree3 (Debian: `apt-get install libembree-dev`). Set `EMBREE_LIB_DIR`
//! to a folder holding libembree3.so to use another installation. Also records which
//! pathspace-accel source was built (git commit, and whether its folder had local changes), so
//! that the report says what "ours" was.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    println!("cargo:rerun-if-env-changed=EMBREE_LIB_DIR");
    if let Ok(dir) = std::env::var("EMBREE_LIB_DIR") {
        println!("cargo:rustc-link-search=native={dir}");
    }
    println!("cargo:rustc-link-lib=dylib=embree3");

    println!("cargo:rerun-if-changed=../../crates/pathspace-accel/src");
    println!("cargo:rerun-if-changed=../../.git/HEAD");
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(&[
        "status",
        "--porcelain",
        "--",
        "../../crates/pathspace-accel",
    ])
    .map(|s| if s.is_empty() { "" } else { " + local changes" })
    .unwrap_or("");
    println!("cargo:rustc-env=ACCEL_SOURCE={commit}{dirty}");
}
