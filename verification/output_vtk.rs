//! Round trip of the ParaView output: a written `.vtu` is parsed with an independent XML
//! reader (roxmltree) and its point count, array names and values are compared with the
//! particle data it was written from; a short SPH run with `[output] vtk = true` leaves a
//! `particles.pvd` collection that lists every snapshot with the time of its history row.

use std::path::PathBuf;

use chainsph::output::vtk;
use chainsph::scene::{self, Scene};
use chainsph::sph::particles::{ParticleInit, ParticleKind, Particles};

/// Values are written with 10 significant figures (`{:.9e}`), so a parsed value differs from
/// the original by at most half a unit in the 10th figure: relative 5e-10 (plus a floor for
/// exact zeros). Exact bound of the format, not a measurement.
const REL_TOL: f64 = 5.0e-10;

fn tmp(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let d = std::env::temp_dir().join(format!(
        "chainsph_vtk_{name}_{}_{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= REL_TOL * b.abs().max(1e-300)
}

/// The numbers in a `<DataArray>` element.
fn numbers(node: roxmltree::Node) -> Vec<f64> {
    node.text()
        .unwrap_or("")
        .split_whitespace()
        .map(|t| t.parse::<f64>().expect("a number"))
        .collect()
}

/// A small particle set: 7 fluid, 3 wall particles, with distinct values in every array.
fn particles() -> Particles {
    let mut p = Particles::new();
    for i in 0..10 {
        let f = i as f64;
        let kind = match i {
            0..=6 => ParticleKind::Fluid,
            7 | 8 => ParticleKind::Wall(0),
            _ => ParticleKind::Wall(1),
        };
        p.push(ParticleInit {
            kind,
            x: 0.1 * f + 1.0 / 3.0,
            y: 0.05 * f - 0.2,
            vx: (0.7 * f).sin(),
            vy: -1e-7 * f,
            rho: 1.0 + 1e-3 * f,
            mass: 0.01,
        })
        .unwrap();
    }
    for i in 0..10 {
        let f = i as f64;
        p.p_mut()[i] = 2.5e-3 * f - 0.01;
        p.tau_xx_mut()[i] = 1.0 + f * f;
        p.tau_yy_mut()[i] = -0.5 * f;
        p.tau_xy_mut()[i] = std::f64::consts::PI * f;
    }
    p
}

/// Requirement: a written `.vtu` is a well-formed VTK UnstructuredGrid that an XML reader
/// parses, with NumberOfPoints = number of particles, one vertex cell per particle, the point
/// arrays velocity, rho, p, wall, tau_p_xx, tau_p_yy, tau_p_xy and the TimeValue field, and
/// every value equal to the particle data within the 10-figure format. Against: the
/// particles written.
#[test]
fn vtu_round_trip() {
    let d = tmp("rt");
    let p = particles();
    let fluid = p.fluid_count();
    let path = vtk::write_snapshot(&d, 3, 0.125, &p, fluid, true).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the .vtu is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("type"), Some("UnstructuredGrid"));
    let piece = doc
        .descendants()
        .find(|n| n.has_tag_name("Piece"))
        .expect("a Piece");
    assert_eq!(piece.attribute("NumberOfPoints"), Some("10"));
    assert_eq!(piece.attribute("NumberOfCells"), Some("10"));
    let array = |parent: &str, name: Option<&str>| -> (roxmltree::Node, Vec<f64>) {
        let par = doc
            .descendants()
            .find(|n| n.has_tag_name(parent))
            .unwrap_or_else(|| panic!("no <{parent}>"));
        let node = par
            .children()
            .find(|n| {
                n.has_tag_name("DataArray") && (name.is_none() || n.attribute("Name") == name)
            })
            .unwrap_or_else(|| panic!("no array {name:?} in <{parent}>"));
        (node, numbers(node))
    };
    // time
    let (_, t) = array("FieldData", Some("TimeValue"));
    assert_eq!(t, vec![0.125]);
    // points
    let (node, xyz) = array("Points", None);
    assert_eq!(node.attribute("NumberOfComponents"), Some("3"));
    assert_eq!(xyz.len(), 30);
    for i in 0..10 {
        assert!(close(xyz[3 * i], p.x()[i]), "x[{i}]");
        assert!(close(xyz[3 * i + 1], p.y()[i]), "y[{i}]");
        assert_eq!(xyz[3 * i + 2], 0.0);
    }
    // cells: one vertex (VTK type 1) per point
    let (_, conn) = array("Cells", Some("connectivity"));
    let (_, off) = array("Cells", Some("offsets"));
    let (_, types) = array("Cells", Some("types"));
    assert_eq!(conn, (0..10).map(|i| i as f64).collect::<Vec<_>>());
    assert_eq!(off, (1..=10).map(|i| i as f64).collect::<Vec<_>>());
    assert_eq!(types, vec![1.0; 10]);
    // point data: names, then values
    let pd = doc
        .descendants()
        .find(|n| n.has_tag_name("PointData"))
        .unwrap();
    let names: Vec<&str> = pd
        .children()
        .filter(|n| n.has_tag_name("DataArray"))
        .filter_map(|n| n.attribute("Name"))
        .collect();
    assert_eq!(
        names,
        ["velocity", "rho", "p", "wall", "tau_p_xx", "tau_p_yy", "tau_p_xy"]
    );
    let (node, v) = array("PointData", Some("velocity"));
    assert_eq!(node.attribute("NumberOfComponents"), Some("3"));
    for i in 0..10 {
        assert!(close(v[3 * i], p.vx()[i]), "vx[{i}]");
        assert!(close(v[3 * i + 1], p.vy()[i]), "vy[{i}]");
    }
    let scalars: [(&str, &[f64]); 5] = [
        ("rho", p.rho()),
        ("p", p.p()),
        ("tau_p_xx", p.tau_xx()),
        ("tau_p_yy", p.tau_yy()),
        ("tau_p_xy", p.tau_xy()),
    ];
    for (name, want) in scalars {
        let (_, got) = array("PointData", Some(name));
        assert_eq!(got.len(), 10, "{name}");
        for i in 0..10 {
            assert!(
                close(got[i], want[i]),
                "{name}[{i}]: {} vs {}",
                got[i],
                want[i]
            );
        }
    }
    let (_, wall) = array("PointData", Some("wall"));
    let want: Vec<f64> = (0..10).map(|i| if i < fluid { 0.0 } else { 1.0 }).collect();
    assert_eq!(wall, want);
    // without a polymer the stress arrays are absent
    let path2 = d.join("plain.vtu");
    vtk::write_particles(&path2, &p, fluid, false, None).unwrap();
    let text2 = std::fs::read_to_string(&path2).unwrap();
    let doc2 = roxmltree::Document::parse(&text2).unwrap();
    assert!(!doc2
        .descendants()
        .any(|n| n.attribute("Name").is_some_and(|s| s.starts_with("tau"))));
    std::fs::remove_dir_all(&d).ok();
}

/// Requirement: a channel SPH run with `vtk = true` leaves `particles.pvd`, a VTK Collection
/// that lists every `particles_*.vtu` of the directory once, in order, with the time of the
/// corresponding history.csv row (and of the file's TimeValue); every listed file parses and
/// has the same point count. Against: the directory listing and history.csv.
#[test]
fn pvd_lists_every_snapshot_with_its_time() {
    let text = r#"[scene]
kind = "couette"
t_end = 0.05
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
fields = 20
seed = 5

[output]
vtk = true
figures = false
"#;
    let Scene::Channel(c) = scene::parse_scene(text).expect("valid scene") else {
        panic!("not a channel scene")
    };
    let d = tmp("pvd");
    chainsph::run::channel::run(&c, &d, &mut chainsph::run::Silent).expect("run");
    let pvd = std::fs::read_to_string(d.join(vtk::COLLECTION_FILE)).expect("particles.pvd");
    let doc = roxmltree::Document::parse(&pvd).expect("the .pvd is well-formed XML");
    assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
    let sets: Vec<(String, f64)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| {
            (
                n.attribute("file").unwrap().to_string(),
                n.attribute("timestep").unwrap().parse::<f64>().unwrap(),
            )
        })
        .collect();
    let mut on_disk: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".vtu"))
        .collect();
    on_disk.sort();
    let listed: Vec<String> = sets.iter().map(|(f, _)| f.clone()).collect();
    assert_eq!(
        listed, on_disk,
        "the .pvd must list every .vtu once, in order"
    );
    let hist = std::fs::read_to_string(d.join("history.csv")).unwrap();
    let times: Vec<f64> = hist
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times.len(), sets.len(), "one snapshot per history row");
    let mut npoints = None;
    for ((file, t), th) in sets.iter().zip(&times) {
        assert!(close(*t, *th), "{file}: pvd time {t} vs history {th}");
        let vtu = std::fs::read_to_string(d.join(file)).unwrap();
        let doc = roxmltree::Document::parse(&vtu).unwrap();
        let tv = doc
            .descendants()
            .find(|n| n.attribute("Name") == Some("TimeValue"))
            .map(numbers)
            .unwrap();
        assert_eq!(tv, vec![*t], "{file}: TimeValue");
        let n = doc
            .descendants()
            .find(|n| n.has_tag_name("Piece"))
            .and_then(|n| n.attribute("NumberOfPoints"))
            .unwrap()
            .to_string();
        assert!(
            npoints.get_or_insert(n.clone()) == &n,
            "{file}: point count changed"
        );
    }
    std::fs::remove_dir_all(&d).ok();
}
