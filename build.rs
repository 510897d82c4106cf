//! Embeds the run-time search path of the project-local MuJoCo library
//! (installed by `scripts/setup-mujoco.sh`) into every binary, test and bench,
//! so nothing needs `LD_LIBRARY_PATH`.
use std::path::PathBuf;

fn main() {
    let lib = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"))
        .join("third_party/mujoco/lib");
    if !lib.join("libmujoco.so").exists() {
        println!(
            "cargo::warning=MuJoCo is not installed in {}; run scripts/setup-mujoco.sh",
            lib.display()
        );
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", lib.display());
    // and relative to the executable, for binaries in target/<profile>/ and tests, benches
    // and examples one level deeper: a checkout moved with its target/ keeps finding the
    // library (cargo does not rerun this script for a new CARGO_MANIFEST_DIR, so the
    // absolute path above can be a stale directory's)
    for up in ["../..", "../../.."] {
        println!("cargo::rustc-link-arg=-Wl,-rpath,$ORIGIN/{up}/third_party/mujoco/lib");
    }
    println!("cargo::rerun-if-changed=build.rs");
}
