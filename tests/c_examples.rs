//! The library as a C/C++ host gets it, as part of `cargo test --release`:
//!
//! 1. the top-level CMakeLists.txt builds it (through cargo, on this target directory, so
//!    nothing is compiled twice) and installs it into a temporary prefix; the installed files,
//!    the SONAME, the symlinks and the stripped debug info are checked;
//! 2. examples_c/ is configured against that prefix with `find_package(smoothcontact)`, built
//!    and run with ctest (the C examples, the C++ wrapper, static linking, the dlopen reload);
//! 3. a program is built with `pkg-config --cflags --libs smoothcontact` from a moved copy of
//!    the prefix (the package files are relocatable) and run;
//! 4. tests/downstream/ takes the source tree with `add_subdirectory()` and runs its programs.
//!
//! A machine without cmake, a C compiler, pkg-config or readelf fails these tests (they are
//! not skipped): .ci/run installs them (`apt-get install cmake gcc g++ pkg-config binutils`).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Cargo.toml's version, and the SONAME build.rs gives the shared library.
const VERSION: &str = env!("CARGO_PKG_VERSION");
fn soname() -> String {
    format!("libsmoothcontact.so.{}.{}", env!("CARGO_PKG_VERSION_MAJOR"), env!("CARGO_PKG_VERSION_MINOR"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Scratch space of this test binary (target/tmp).
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    // A fresh tree each time: no stale cache from another compiler or prefix.
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap_or_else(|e| panic!("remove {}: {e}", dir.display()));
    }
    dir
}

/// The CMake arguments that make its cargo build reuse what `cargo test` built: the same target
/// directory, the same cargo, and `--test c_examples` (fresh: it is running) so that cargo
/// unifies the dev-dependencies' features as `cargo test` does. A plain `cargo build --lib`
/// resolves `either` and `plotters` with fewer features, which changes the library's unit;
/// its cdylib has no hash in its file name, so the two builds would overwrite each other and
/// recompile the crate on every run.
fn cargo_arguments() -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    vec![
        format!("-DSMOOTHCONTACT_CARGO={cargo}"),
        format!("-DSMOOTHCONTACT_CARGO_TARGET_DIR={}", cargo_target_dir().display()),
        "-DSMOOTHCONTACT_CARGO_FLAGS=--test;c_examples".to_string(),
    ]
}

/// The target directory this test was built in: `<target>/<profile>/deps/<test exe>`.
fn cargo_target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("path of the test executable");
    exe.ancestors().nth(3).expect("<target>/<profile>/deps/<exe>").to_path_buf()
}

fn run(what: &str, command: &mut Command) -> String {
    // Cargo puts <target>/<profile> on LD_LIBRARY_PATH, which beats the programs' RUNPATH:
    // they must find the installed library by themselves.
    let output = command
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run {:?}: {e}", command.get_program()));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        panic!("{what} failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}", output.status);
    }
    format!("{stdout}{stderr}")
}

fn require_tool(tool: &str) {
    if Command::new(tool).arg("--version").output().is_err() {
        panic!(
            "`{tool}` was not found on PATH. These tests need CMake (>= 3.16), a C and C++ compiler, \
             pkg-config and readelf: install them with `apt-get install -y cmake gcc g++ pkg-config binutils` \
             (.ci/run does this on a fresh machine)."
        );
    }
}

/// Configures, builds and installs the library once for every test here; the prefix.
fn installed() -> &'static Path {
    static PREFIX: OnceLock<PathBuf> = OnceLock::new();
    PREFIX.get_or_init(|| {
        for tool in ["cmake", "cc", "readelf"] {
            require_tool(tool);
        }
        let build = scratch("install_build");
        let prefix = scratch("install_prefix");
        println!(
            "{}",
            run(
                "cmake configure (top level)",
                Command::new("cmake")
                    .arg("-S")
                    .arg(root())
                    .arg("-B")
                    .arg(&build)
                    .arg("-DCMAKE_BUILD_TYPE=Release")
                    .args(cargo_arguments()),
            )
        );
        println!("{}", run("cmake --build (top level)", Command::new("cmake").arg("--build").arg(&build)));
        println!(
            "{}",
            run("cmake --install", Command::new("cmake").arg("--install").arg(&build).arg("--prefix").arg(&prefix))
        );
        prefix
    })
}

fn readelf(args: &[&str], file: &Path) -> String {
    run("readelf", Command::new("readelf").args(args).arg(file))
}

/// The DT_NEEDED / DT_SONAME / DT_RUNPATH entries `readelf -d` lists for `tag`.
fn dynamic_entries(file: &Path, tag: &str) -> Vec<String> {
    readelf(&["-d", "-W"], file)
        .lines()
        .filter(|l| l.contains(&format!("({tag})")))
        .filter_map(|l| Some(l[l.find('[')? + 1..l.rfind(']')?].to_string()))
        .collect()
}

fn has_section(file: &Path, section: &str) -> bool {
    readelf(&["-S", "-W"], file).split_whitespace().any(|w| w == section)
}

#[test]
fn install_lays_out_the_library_with_its_soname() {
    let prefix = installed();
    let lib = prefix.join("lib");
    let real = format!("libsmoothcontact.so.{VERSION}");

    // Every installed file with its size (the report lists them).
    let mut files = Vec::new();
    let mut stack = vec![prefix.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let meta = std::fs::symlink_metadata(&path).unwrap();
            if meta.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(prefix).unwrap().display().to_string();
                let what = match std::fs::read_link(&path) {
                    Ok(to) => format!("-> {}", to.display()),
                    Err(_) => format!("{} bytes", meta.len()),
                };
                files.push(format!("{rel} {what}"));
            }
        }
    }
    files.sort();
    println!("installed under {}:\n  {}", prefix.display(), files.join("\n  "));
    let expected = [
        "include/smoothcontact.h".to_string(),
        "include/smoothcontact.hpp".to_string(),
        "lib/.debug/".to_string() + &real + ".debug",
        "lib/cmake/smoothcontact/smoothcontactConfig.cmake".to_string(),
        "lib/cmake/smoothcontact/smoothcontactConfigVersion.cmake".to_string(),
        "lib/libsmoothcontact.a".to_string(),
        "lib/libsmoothcontact.so -> ".to_string() + &soname(),
        "lib/".to_string() + &real,
        format!("lib/{} -> {real}", soname()),
        "lib/pkgconfig/smoothcontact.pc".to_string(),
    ];
    for e in &expected {
        assert!(files.iter().any(|f| f.starts_with(e.as_str())), "{e} is not installed: {files:?}");
    }
    assert_eq!(files.len(), expected.len(), "unexpected installed files: {files:?}");

    // The SONAME is the MAJOR.MINOR name the symlink provides; nothing absolute is baked in.
    let so = lib.join(&real);
    assert_eq!(dynamic_entries(&so, "SONAME"), vec![soname()]);
    assert!(dynamic_entries(&so, "RUNPATH").is_empty() && dynamic_entries(&so, "RPATH").is_empty());
    // Debug info split off: none in the library, a debuglink to the file that has it.
    assert!(!has_section(&so, ".debug_info"), "{} still has .debug_info", so.display());
    assert!(has_section(&so, ".gnu_debuglink"), "{} has no .gnu_debuglink", so.display());
    assert!(has_section(&lib.join(".debug").join(real.clone() + ".debug"), ".debug_info"));
    assert!(!has_section(&lib.join("libsmoothcontact.a"), ".debug_info"), "the static library has debug info");

    // The installed header is the checked-in one (tests/header.rs: the generated one).
    for header in ["smoothcontact.h", "smoothcontact.hpp"] {
        assert_eq!(
            std::fs::read(prefix.join("include").join(header)).unwrap(),
            std::fs::read(root().join("include").join(header)).unwrap(),
            "{header}"
        );
    }
}

/// Configures `examples_c/` against the installed package in the scratch directory `name`
/// with the extra CMake arguments, builds it and runs ctest; fails unless every program in
/// `must_run` was run (and every test passed). Returns the build directory.
fn examples_c_under_ctest(name: &str, cmake_args: &[&str], must_run: &[&str]) -> PathBuf {
    require_tool("ctest");
    let prefix = installed();
    let build = scratch(name);
    println!(
        "{}",
        run(
            &format!("cmake configure ({name})"),
            Command::new("cmake")
                .arg("-S")
                .arg(root().join("examples_c"))
                .arg("-B")
                .arg(&build)
                .arg("-DCMAKE_BUILD_TYPE=Release")
                .args(cmake_args)
                .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display())),
        )
    );
    println!(
        "{}",
        run(&format!("cmake --build ({name})"), Command::new("cmake").arg("--build").arg(&build).arg("-j2"))
    );
    let tests = run(
        &format!("ctest ({name})"),
        Command::new("ctest").current_dir(&build).args(["--output-on-failure", "--no-tests=error"]),
    );
    println!("{tests}");
    for test in must_run {
        assert!(tests.contains(&format!(": {test} ")), "ctest did not run {test}:\n{tests}");
    }
    build
}

#[test]
fn examples_c_build_against_the_installed_package_and_pass_under_ctest() {
    let build = examples_c_under_ctest(
        "examples_c",
        &[],
        &["cpp_wrapper", "reload", "reload_large_scene", "header_c_static", "bad_input", "fuzz_api", "drape", "grasp"],
    );
    // The programs record the SONAME and find it through the rpath CMake gave them.
    let needed = dynamic_entries(&build.join("hanging_bar"), "NEEDED");
    assert!(needed.contains(&soname()), "hanging_bar needs {needed:?}");
}

/// The same examples built with `-fsanitize=address,undefined` (`-DSC_SANITIZE=ON`; the
/// Rust library itself is not instrumented, its allocations go through the sanitizer's
/// malloc) and run under ctest, with a shorter fuzzer budget.
#[test]
fn examples_c_pass_under_address_and_undefined_behaviour_sanitizers() {
    let args = ["-DSC_SANITIZE=ON", "-DSC_FUZZ_CALLS=500"];
    examples_c_under_ctest("examples_c_sanitized", &args, &["bad_input", "host_state", "fuzz_api", "cpp_wrapper"]);
}

#[test]
fn a_program_builds_with_pkg_config_flags_from_a_moved_prefix() {
    require_tool("pkg-config");
    let prefix = installed();
    // The package files find the prefix from where they are: use a copy somewhere else.
    let moved = scratch("pkg_config_prefix");
    run("cp -a", Command::new("cp").arg("-a").arg(prefix).arg(&moved));
    let pkg_config = |args: &[&str]| {
        let out = run(
            "pkg-config",
            Command::new("pkg-config")
                .args(args)
                .arg("smoothcontact")
                .env("PKG_CONFIG_PATH", moved.join("lib/pkgconfig")),
        );
        out.split_whitespace().map(str::to_string).collect::<Vec<_>>()
    };
    assert_eq!(pkg_config(&["--modversion"]), vec![VERSION.to_string()]);
    let libdir = pkg_config(&["--variable=libdir"]).join(" ");
    assert_eq!(
        std::fs::canonicalize(&libdir).unwrap(),
        std::fs::canonicalize(moved.join("lib")).unwrap(),
        "libdir of the moved prefix"
    );
    let exe = moved.join("free_fall");
    let mut cc = Command::new("cc");
    cc.arg(root().join("tests/downstream/free_fall.c")).arg("-o").arg(&exe);
    cc.args(pkg_config(&["--cflags", "--libs"])).arg(format!("-Wl,-rpath,{libdir}")).arg("-lm");
    run("cc with pkg-config flags", &mut cc);
    assert_eq!(dynamic_entries(&exe, "NEEDED").iter().filter(|n| n.contains("smoothcontact")).count(), 1);
    assert!(dynamic_entries(&exe, "NEEDED").contains(&soname()));
    let out = run("free_fall (pkg-config)", &mut Command::new(&exe));
    println!("{out}");
    assert!(out.contains(&format!("smoothcontact {VERSION}")), "{out}");
}

#[test]
fn a_host_project_takes_the_source_tree_with_add_subdirectory() {
    for tool in ["cmake", "ctest", "cc"] {
        require_tool(tool);
    }
    let build = scratch("downstream_subdirectory");
    println!(
        "{}",
        run(
            "cmake configure (tests/downstream, add_subdirectory)",
            Command::new("cmake")
                .arg("-S")
                .arg(root().join("tests/downstream"))
                .arg("-B")
                .arg(&build)
                .arg("-DCMAKE_BUILD_TYPE=Release")
                .arg(format!("-DSMOOTHCONTACT_SOURCE_DIR={}", root().display()))
                .args(cargo_arguments()),
        )
    );
    println!("{}", run("cmake --build (downstream)", Command::new("cmake").arg("--build").arg(&build)));
    let tests =
        run("ctest", Command::new("ctest").current_dir(&build).args(["--output-on-failure", "--no-tests=error"]));
    println!("{tests}");
    assert!(tests.contains("100% tests passed"), "{tests}");
}
