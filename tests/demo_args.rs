//! The demo's command line: `--help` and `--out DIR`; anything else is refused with a
//! message and exit code 2, and writes nothing (it used to write 124 files into a folder
//! named after the unknown argument).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn demo(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_demo")).args(args).current_dir(cwd).output().expect("run the demo")
}

/// An empty scratch folder to run the demo in.
fn empty_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("demo_args").join(name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

#[test]
fn help_prints_the_usage_and_writes_nothing() {
    for flag in ["--help", "-h"] {
        let dir = empty_dir(&format!("help{flag}"));
        let out = demo(&dir, &[flag]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{flag}: {:?}", out.status);
        assert!(stdout.starts_with("usage: demo [--out DIR] [--help]") && stdout.contains("--out DIR"), "{stdout}");
        assert!(entries(&dir).is_empty(), "{flag} wrote {:?}", entries(&dir));
    }
}

#[test]
fn bad_arguments_exit_with_2_name_the_argument_and_write_nothing() {
    let cases: [(&[&str], &str); 6] = [
        (&["--bogus"], "unknown option '--bogus'"),
        (&["out_here"], "unexpected argument 'out_here'"),
        (&["--out"], "--out needs a folder"),
        (&["--out="], "--out needs a folder, got an empty one"),
        (&["--out", "a", "--out", "b"], "--out is given twice (again as 'b')"),
        (&["--out", "a", "--verbose"], "unknown option '--verbose'"),
    ];
    for (i, (args, message)) in cases.iter().enumerate() {
        let dir = empty_dir(&format!("bad{i}"));
        let out = demo(&dir, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message) && stderr.contains("--help"), "{args:?}: {stderr}");
        assert!(entries(&dir).is_empty(), "{args:?} wrote {:?}", entries(&dir));
    }
}

#[test]
fn out_dir_receives_every_frame_and_the_stats() {
    let dir = empty_dir("run");
    let out = demo(&dir, &["--out=frames/here"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Only the asked-for folder is made.
    assert_eq!(entries(&dir), vec!["frames".to_string()]);
    let files = entries(&dir.join("frames/here"));
    // The grasp: 80 steps of 0.01 s, every other one a frame, plus the initial one; the
    // glass and the fingertips as OBJ, the fingertips' tets as VTK; stats.
    let frames = 41;
    assert_eq!(files.len(), 3 * frames + 1, "{files:?}");
    for f in 0..frames {
        for name in [format!("glass_{f:04}.obj"), format!("fingertips_{f:04}.obj"), format!("fingertips_{f:04}.vtk")] {
            assert!(files.contains(&name), "{name} is missing");
        }
    }
    // One line per step after the header; the last step's glass is as high as the
    // fingertip's face less its sag in the squeeze (slip under 2 mm since t = 0; the
    // firm grasp's slip over the lift is 2.7e-6 m, tests/grasp.rs), 10 cm up.
    let stats = std::fs::read_to_string(dir.join("frames/here/stats.csv")).unwrap();
    assert_eq!(stats.lines().count(), 1 + 80);
    let header: Vec<&str> = stats.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = stats.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let column = |name: &str| last[header.iter().position(|h| *h == name).unwrap()];
    assert!((column("time") - 0.8).abs() < 1e-9, "{}", column("time"));
    assert!(column("glass_height") > 0.095, "the glass is at {} m", column("glass_height"));
    assert!(column("slip").abs() < 2e-3, "slip {} m", column("slip"));
    // The summary names the rise and the slip.
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("the glass rose") && stdout.contains("slip"), "{stdout}");
}
