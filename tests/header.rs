//! The checked-in header must be exactly what build.rs generates from src/ffi/.
//! After changing the C layer, run `SC_BLESS=1 cargo build` and commit include/smoothcontact.h.

const GENERATED: &str = include_str!(concat!(env!("OUT_DIR"), "/smoothcontact.h"));
const CHECKED_IN_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/include/smoothcontact.h");

/// A short line diff: the first differing region, with a few lines of context.
fn describe_difference(old: &str, new: &str) -> String {
    let old: Vec<&str> = old.lines().collect();
    let new: Vec<&str> = new.lines().collect();
    let first = old.iter().zip(&new).position(|(a, b)| a != b).unwrap_or(old.len().min(new.len()));
    // Lines in common at the end, so the report covers only the changed middle.
    let mut tail = 0;
    while tail < old.len() - first && tail < new.len() - first && old[old.len() - 1 - tail] == new[new.len() - 1 - tail]
    {
        tail += 1;
    }
    let mut out = String::new();
    let context = first.saturating_sub(3);
    for (i, line) in old.iter().enumerate().take(first).skip(context) {
        out += &format!("  {:5}   {line}\n", i + 1);
    }
    const MAX: usize = 40;
    for (i, line) in old[first..old.len() - tail].iter().enumerate().take(MAX) {
        out += &format!("- {:5}   {line}\n", first + i + 1);
    }
    for (i, line) in new[first..new.len() - tail].iter().enumerate().take(MAX) {
        out += &format!("+ {:5}   {line}\n", first + i + 1);
    }
    out
}

#[test]
fn checked_in_header_matches_the_generated_one() {
    let checked_in = std::fs::read_to_string(CHECKED_IN_PATH)
        .unwrap_or_else(|e| panic!("cannot read {CHECKED_IN_PATH}: {e}; run `SC_BLESS=1 cargo build`"));
    if checked_in != GENERATED {
        panic!(
            "include/smoothcontact.h is out of date with src/ffi/ (- checked in, + generated):\n{}\n\
             Run `SC_BLESS=1 cargo build` and commit include/smoothcontact.h.",
            describe_difference(&checked_in, GENERATED)
        );
    }
}

#[test]
fn header_has_the_version_macros_of_the_crate() {
    for (name, value) in [
        ("SC_VERSION_MAJOR", env!("CARGO_PKG_VERSION_MAJOR")),
        ("SC_VERSION_MINOR", env!("CARGO_PKG_VERSION_MINOR")),
        ("SC_VERSION_PATCH", env!("CARGO_PKG_VERSION_PATCH")),
    ] {
        let line = format!("#define {name} {value}");
        assert!(GENERATED.lines().any(|l| l == line), "header lacks `{line}`");
    }
}

#[test]
fn header_declares_the_contract() {
    // Names from docs/API.md (Conventions, Status codes, World, Bodies); the C examples check types.
    let names = [
        "SC_OK 0",
        "SC_ERROR_NULL_ARGUMENT 1",
        "SC_ERROR_INVALID_ARGUMENT 2",
        "SC_ERROR_INVALID_MESH 3",
        "SC_ERROR_INVALID_HANDLE 4",
        "SC_ERROR_UNINITIALIZED_DEF 5",
        "SC_ERROR_SOLVER_FAILED 6",
        "SC_ERROR_INTERNAL 7",
        "SC_ELASTIC_STABLE_NEO_HOOKEAN 0",
        "SC_ELASTIC_NEO_HOOKEAN 1",
        "sc_status_string(",
        "sc_last_error_message(",
        "sc_version_string(",
        "sc_default_world_def(",
        "sc_world_create(",
        "sc_world_destroy(",
        "sc_world_step(",
        "sc_world_set_gravity(",
        "sc_world_get_step_stats(",
        "sc_default_solid_def(",
        "sc_world_add_solid(",
        "sc_world_add_kinematic_mesh(",
        "sc_world_remove_body(",
        "sc_body_set_animated_vertices(",
        "sc_body_set_animated_positions(",
        "sc_body_get_vertex_count(",
        "sc_body_get_positions(",
        "sc_body_get_velocities(",
        "sc_body_set_velocities(",
        "sc_body_set_positions(",
        "sc_body_set_external_forces(",
        "sc_body_get_surface_triangles(",
        "typedef struct ScWorld ScWorld;",
        "typedef struct ScBodyId {",
        "typedef struct ScWorldDef {",
        "typedef struct ScSolidDef {",
        "typedef struct ScStepStats {",
        "extern \"C\"",
    ];
    for name in names {
        assert!(GENERATED.contains(name), "header lacks `{name}`");
    }
}
