//! Figures from every run: `chainsph run` leaves PNG figures next to its CSVs (channel:
//! probe histories and profiles; homogeneous: τ_xy, N1 and molecular observables), with the
//! analytic solution overlaid where the scene has one, and `[output] figures = false` turns
//! them off. Runs the real binary on short scenes.

use std::path::{Path, PathBuf};
use std::process::Command;

use chainsph::output::run_figures::{self, thin};
use chainsph::scene::{self, Scene};
use chainsph::verify::Style;

const BIN: &str = env!("CARGO_BIN_EXE_chainsph");

/// Start-up Couette, Hookean dumbbells, SPH 10 across, N_f = 50, to t = 0.3 (~1 s).
const COUETTE: &str = r#"[scene]
kind = "couette"
t_end = 0.3
output_interval = 0.01

[flow]
re = 1.0
wi = 1.0
beta = 0.5

[sph]
particles_across = 10

[polymer]
spring = "hookean"
beads = 2
fields = 50
seed = 5
"#;

/// Homogeneous start-up shear of Hookean chains M = 3 with molecular observables (~0.2 s).
const HOM: &str = r#"[scene]
kind = "homogeneous"
flow = "shear"
rate = 2.0
t_end = 2.0
dt = 0.01
output_interval = 0.05

[polymer]
spring = "hookean"
beads = 3
fields = 200
seed = 7

[observables]
molecular = true
"#;

fn tmp(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let d = std::env::temp_dir().join(format!(
        "chainsph_figs_{name}_{}_{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(dir: &Path, text: &str) -> PathBuf {
    let scene = dir.join("scene_in.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(BIN)
        .env("RAYON_NUM_THREADS", "2")
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("spawn chainsph");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn pngs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".png"))
        .collect();
    v.sort();
    v
}

/// A PNG of the figure size with plausible content: the signature, an IHDR of 900×600, and
/// a size between 20 kB (a figure with axes, labels and data; the smallest measured on
/// 2026-12-15 was 66 kB) and 2 MB (an unthinned marker cloud).
fn assert_plausible_png(path: &Path) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{}: not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    assert_eq!((w, h), (900, 600), "{}", path.display());
    assert!(
        (20_000..2_000_000).contains(&b.len()),
        "{}: {} bytes",
        path.display(),
        b.len()
    );
}

/// The numbers of one column of a CSV, parsed independently of the library.
fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{name}"));
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

/// Requirement: a channel run leaves history_u, history_tau_p_xy, profiles_u and
/// profiles_tau_p_xy PNGs (plausible sizes); the τ_p,xy history figure's markers are the
/// CSV's t, τ_p,xy and SE at the probe (every row, since there are fewer than the marker
/// limit), it overlays the Oldroyd-B series, and the PNG on disk is the rendering of exactly
/// that figure (re-rendered byte for byte). Against: history.csv. Exact.
#[test]
fn channel_run_writes_figures_matching_the_csv() {
    let d = tmp("ch");
    let out = run(&d, COUETTE);
    assert_eq!(
        pngs(&out),
        [
            "history_tau_p_xy.png",
            "history_u.png",
            "profiles_tau_p_xy.png",
            "profiles_u.png"
        ]
    );
    for p in pngs(&out) {
        assert_plausible_png(&out.join(p));
    }
    let sc = scene::parse_scene(COUETTE).unwrap();
    let figs = run_figures::figures_for(&sc, &out).unwrap();
    let fig = figs.iter().find(|f| f.name == "history_tau_p_xy").unwrap();
    let hist = out.join("history.csv");
    let t = csv_column(&hist, "t");
    let tau = csv_column(&hist, "tau_p_xy_y0.5");
    let se = csv_column(&hist, "tau_p_xy_se_y0.5");
    assert!(
        t.len() <= run_figures::MAX_MARKERS && t.len() == 31,
        "{}",
        t.len()
    );
    let s = fig
        .series
        .iter()
        .find(|s| s.label == "τ_p,xy at y = 0.5")
        .expect("the y = 0.5 probe series");
    assert_eq!(s.style, Style::Points);
    assert_eq!(s.x, t);
    assert_eq!(s.y, tau);
    assert_eq!(s.yerr.as_ref(), Some(&se));
    assert!(
        fig.series
            .iter()
            .any(|s| s.style == Style::Line && s.label.starts_with("Oldroyd-B")),
        "no analytic overlay"
    );
    // the PNG written by the run is the rendering of this figure
    let again = d.join("again.png");
    chainsph::output::figures::render_png(fig, &again).unwrap();
    assert_eq!(
        std::fs::read(&again).unwrap(),
        std::fs::read(out.join("history_tau_p_xy.png")).unwrap(),
        "the run's PNG is not the figure of the CSV data"
    );
    // profiles: each marker series is one output time of profile.csv
    let prof = out.join("profile.csv");
    let pt = csv_column(&prof, "t");
    let pu = csv_column(&prof, "u");
    let fig = figs.iter().find(|f| f.name == "profiles_u").unwrap();
    let marks: Vec<_> = fig
        .series
        .iter()
        .filter(|s| s.style == Style::Points)
        .collect();
    assert!(
        (2..=4).contains(&marks.len()),
        "{} profile times",
        marks.len()
    );
    let last = marks.last().unwrap();
    let t_last = *pt.last().unwrap();
    let want: Vec<f64> = pt
        .iter()
        .zip(&pu)
        .filter(|(t, _)| **t == t_last)
        .map(|(_, u)| *u)
        .collect();
    assert_eq!(
        last.y, want,
        "last profile is not the CSV's last output time"
    );
    std::fs::remove_dir_all(&d).ok();
}

/// Requirement: a homogeneous run leaves τ_xy, N1, stretch, orientation-angle and thickness
/// figures; the N1 figure's markers are the CSV's (thinned rows when there are more than the
/// marker limit) with its SE, and for Hookean chains it overlays the exact Rouse-mode
/// start-up. Against: history.csv. Exact.
#[test]
fn homogeneous_run_writes_figures_with_the_rouse_overlay() {
    let d = tmp("hom");
    let out = run(&d, HOM);
    assert_eq!(
        pngs(&out),
        [
            "history_n1.png",
            "history_orientation_angle.png",
            "history_stretch.png",
            "history_tau_xy.png",
            "history_thickness.png"
        ]
    );
    for p in pngs(&out) {
        assert_plausible_png(&out.join(p));
    }
    let sc = scene::parse_scene(HOM).unwrap();
    let figs = run_figures::figures_for(&sc, &out).unwrap();
    let fig = figs.iter().find(|f| f.name == "history_n1").unwrap();
    let hist = out.join("history.csv");
    let idx = thin(csv_column(&hist, "t").len());
    let pick = |c: &str| -> Vec<f64> {
        let v = csv_column(&hist, c);
        idx.iter().map(|&i| v[i]).collect()
    };
    let s = &fig.series[0];
    assert_eq!(s.x, pick("t"));
    assert_eq!(s.y, pick("n1"));
    assert_eq!(s.yerr.as_ref(), Some(&pick("n1_se")));
    let r = fig
        .series
        .iter()
        .find(|s| s.style == Style::Line)
        .expect("Rouse overlay");
    // the overlay is the exact start-up: N1 = Σ_k 2 Wi² λ_k² [1 − (1 + t/λ_k) e^{−t/λ_k}]
    let (_, n1_end) = chainsph::analytic::rouse::startup_shear(3, 2.0, *r.x.last().unwrap());
    assert!((r.y.last().unwrap() - n1_end).abs() <= 1e-9 * n1_end.abs());
    std::fs::remove_dir_all(&d).ok();
}

/// Requirement: `[output] figures = false` writes no PNG (and is a validated key: a
/// non-boolean is refused naming it). Against: the directory listing; the error text.
#[test]
fn figures_false_turns_them_off() {
    let d = tmp("off");
    let out = run(&d, &format!("{HOM}\n[output]\nfigures = false\n"));
    assert!(pngs(&out).is_empty(), "{:?}", pngs(&out));
    assert!(out.join("history.csv").is_file());
    let e = scene::parse_scene(&format!("{HOM}\n[output]\nfigures = 3\n")).unwrap_err();
    assert!(e.to_string().contains("figures"), "{e}");
    let Scene::Homogeneous(h) = scene::parse_scene(HOM).unwrap() else {
        panic!()
    };
    assert!(h.figures, "figures are on by default");
    std::fs::remove_dir_all(&d).ok();
}

/// Requirement: a run that stops for instability (exit 1, the diagnosis printed) still leaves
/// its figures, drawn from the rows written before the stop. The scene forces it: Δt = 0.05
/// L/U, 40× the viscous limit, with `allow_unstable_dt` (measured 2026-12-15: stops at step 5,
/// t = 0.2, density deviation 10 % > 5 %). Against: the directory listing.
#[test]
fn unstable_run_still_leaves_figures() {
    let d = tmp("unstable");
    let text = COUETTE.replace("t_end = 0.3", "t_end = 2.0").replace(
        "particles_across = 10",
        "particles_across = 10\ndt = 0.05\nallow_unstable_dt = true",
    );
    let scene = d.join("scene_in.toml");
    std::fs::write(&scene, text).unwrap();
    let out = d.join("out");
    let o = Command::new(BIN)
        .env("RAYON_NUM_THREADS", "2")
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("spawn chainsph");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("output so far kept"), "{err}");
    assert_eq!(
        pngs(&out),
        [
            "history_tau_p_xy.png",
            "history_u.png",
            "profiles_tau_p_xy.png",
            "profiles_u.png"
        ],
        "{err}"
    );
    std::fs::remove_dir_all(&d).ok();
}
