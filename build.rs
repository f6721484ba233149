//! Generates the C header from `src/ffi/` (and only it) with cbindgen, into
//! `$OUT_DIR/smoothcontact.h`. A build never writes into the source tree: `tests/header.rs`
//! fails when the checked-in `include/smoothcontact.h` differs, and `SC_BLESS=1 cargo build`
//! copies the generated header over it.

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    println!("cargo:rerun-if-changed=src/ffi");
    println!("cargo:rerun-if-env-changed=SC_BLESS");
    // So that `SC_BLESS=1 cargo build` also repairs a hand-edited checked-in header.
    println!("cargo:rerun-if-changed=include/smoothcontact.h");

    // The shared library's SONAME, libsmoothcontact.so.MAJOR.MINOR (before 1.0 a minor release
    // may change the ABI, so the minor is part of it): a host linked against it records this
    // name, not the build path, and finds it through its rpath or the loader's search path.
    // The top-level CMakeLists.txt installs the library under this name (plus symlinks).
    let major_minor =
        format!("{}.{}", env::var("CARGO_PKG_VERSION_MAJOR").unwrap(), env::var("CARGO_PKG_VERSION_MINOR").unwrap());
    if env::var("CARGO_CFG_TARGET_OS").is_ok_and(|os| os == "linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libsmoothcontact.so.{major_minor}");
    }

    let mut config =
        cbindgen::Config::from_file(root.join("cbindgen.toml")).unwrap_or_else(|e| panic!("cbindgen.toml: {e}"));
    let version = |part: &str| env::var(format!("CARGO_PKG_VERSION_{part}")).expect("crate version");
    config.after_includes = Some(format!(
        "\n#define SC_VERSION_MAJOR {}\n#define SC_VERSION_MINOR {}\n#define SC_VERSION_PATCH {}\n",
        version("MAJOR"),
        version("MINOR"),
        version("PATCH")
    ));

    // cbindgen follows the `mod` lines of src/ffi/mod.rs: the header lists the modules in
    // that order, and nothing outside src/ffi/ is read.
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(root.join("src").join("ffi").join("mod.rs"))
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen could not generate the header from src/ffi: {e}"));

    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR")).join("smoothcontact.h");
    bindings.write_to_file(&out);

    if env::var("SC_BLESS").is_ok_and(|v| v == "1") {
        let checked_in = root.join("include").join("smoothcontact.h");
        fs::create_dir_all(checked_in.parent().unwrap()).expect("create include/");
        fs::copy(&out, &checked_in)
            .unwrap_or_else(|e| panic!("SC_BLESS: cannot copy to {}: {e}", checked_in.display()));
        println!("cargo:warning=SC_BLESS=1: copied the generated header to include/smoothcontact.h");
    }
}
