//! `--vtk`: the ParaView files of `static`, `modes`, `flutter` and `simulate`, read back with an
//! independent VTK XML reader (the `vtkio` crate) and, for the `.pvd` collections and the field
//! data, which vtkio does not read, with quick-xml.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use vtkio::model::{Attribute, CellType, DataSet, Piece, UnstructuredGridPiece, VertexNumbers};

fn flexwing(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run flexwing")
}

fn flexwing_json(args: &[&str], dir: &Path) -> serde_json::Value {
    let out = flexwing(args, dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexwing-vtk-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A `.vtu` file as read by vtkio: points, cells, point and cell arrays.
struct Grid {
    points: Vec<[f64; 3]>,
    cells: Vec<Vec<usize>>,
    types: Vec<CellType>,
    point_data: Vec<(String, Vec<f64>)>,
    cell_data: Vec<(String, Vec<f64>)>,
}

impl Grid {
    fn read(path: &Path) -> Self {
        let vtk = vtkio::Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("{}: not an unstructured grid", path.display());
        };
        assert_eq!(pieces.len(), 1);
        let Piece::Inline(piece) = pieces.into_iter().next().unwrap() else {
            panic!("not an inline piece");
        };
        let UnstructuredGridPiece {
            points,
            cells,
            data,
        } = *piece;
        let points: Vec<f64> = points.cast_into().unwrap();
        let VertexNumbers::XML {
            connectivity,
            offsets,
        } = cells.cell_verts
        else {
            panic!("not XML cells");
        };
        let mut start = 0;
        let cell_list = offsets
            .iter()
            .map(|&end| {
                let c = connectivity[start as usize..end as usize]
                    .iter()
                    .map(|&p| p as usize)
                    .collect();
                start = end;
                c
            })
            .collect();
        let arrays = |attrs: Vec<Attribute>| {
            attrs
                .into_iter()
                .map(|a| match a {
                    Attribute::DataArray(d) => (d.name, d.data.cast_into::<f64>().unwrap()),
                    Attribute::Field { name, .. } => panic!("unexpected field {name}"),
                })
                .collect()
        };
        Grid {
            points: points.chunks(3).map(|p| [p[0], p[1], p[2]]).collect(),
            cells: cell_list,
            types: cells.types,
            point_data: arrays(data.point),
            cell_data: arrays(data.cell),
        }
    }

    fn point(&self, name: &str) -> Vec<[f64; 3]> {
        let (_, v) = self
            .point_data
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no point data {name}"));
        v.chunks(3).map(|p| [p[0], p[1], p[2]]).collect()
    }

    fn cell(&self, name: &str) -> &[f64] {
        &self
            .cell_data
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no cell data {name}"))
            .1
    }
}

/// The `(timestep, file)` entries of a `.pvd` collection.
fn collection(path: &Path) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut buf = Vec::new();
    let mut out = Vec::new();
    let mut collections = 0;
    loop {
        match reader.read_event(&mut buf).unwrap() {
            quick_xml::events::Event::Start(e) if e.name() == b"Collection" => collections += 1,
            quick_xml::events::Event::Empty(e) if e.name() == b"DataSet" => {
                let mut time = None;
                let mut file = None;
                for a in e.attributes() {
                    let a = a.unwrap();
                    let value = a.unescape_and_decode_value(&reader).unwrap();
                    match a.key {
                        b"timestep" => time = Some(value.parse::<f64>().unwrap()),
                        b"file" => file = Some(value),
                        _ => {}
                    }
                }
                out.push((time.unwrap(), file.unwrap()));
            }
            quick_xml::events::Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    assert_eq!(collections, 1, "{}", path.display());
    out
}

/// The field data of a `.vtu` file: (name, values).
fn field_data(path: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut buf = Vec::new();
    let mut out = Vec::new();
    let mut in_field = false;
    let mut name = None;
    loop {
        match reader.read_event(&mut buf).unwrap() {
            quick_xml::events::Event::Start(e) if e.name() == b"FieldData" => in_field = true,
            quick_xml::events::Event::End(e) if e.name() == b"FieldData" => in_field = false,
            quick_xml::events::Event::Start(e) if in_field && e.name() == b"DataArray" => {
                name = e
                    .attributes()
                    .map(|a| a.unwrap())
                    .find(|a| a.key == b"Name")
                    .map(|a| a.unescape_and_decode_value(&reader).unwrap());
            }
            quick_xml::events::Event::Text(t) if in_field && name.is_some() => {
                let text = t.unescape_and_decode(&reader).unwrap();
                let values = text
                    .split_ascii_whitespace()
                    .map(|v| v.parse().unwrap())
                    .collect();
                out.push((name.take().unwrap(), values));
            }
            quick_xml::events::Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    out
}

fn field(path: &Path, name: &str) -> Vec<f64> {
    field_data(path)
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("{}: no field {name}", path.display()))
        .1
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Every frame of a collection: the deformed points are the reference points plus the
/// displacement, bit for bit (what Warp By Vector of reference.vtu computes).
fn assert_warp_reproduces(dir: &Path, reference: &Grid, frame: &str) {
    let g = Grid::read(&dir.join(frame));
    assert_eq!(g.points.len(), reference.points.len(), "{frame}");
    assert_eq!(g.cells, reference.cells, "{frame}");
    for (p, (r, d)) in g
        .points
        .iter()
        .zip(reference.points.iter().zip(g.point("displacement")))
    {
        for k in 0..3 {
            assert_eq!(
                p[k].to_bits(),
                (r[k] + d[k]).to_bits(),
                "{frame}: {p:?} {r:?} {d:?}"
            );
        }
    }
}

#[test]
fn static_ribbon_is_the_reference_warped_by_the_displacement() {
    let dir = temp_dir("static");
    // The Patil wing (8 elements, chord 1 m) with its reference axis moved to 30 % chord and a
    // tip force and twisting moment, so the sections turn.
    let deck = format!(
        "{}\n[[point_loads]]\npoint = \"tip\"\nforce = [0.0, 0.0, 20.0]\nmoment = [5.0, 0.0, 0.0]\nfollower = false\n",
        flexwing::deck::PATIL_WING
    );
    std::fs::write(dir.join("tip.toml"), deck).unwrap();
    let v = flexwing_json(
        &[
            "static",
            "tip.toml",
            "--set",
            "wing.aero.reference_axis=0.3",
            "--vtk",
            "--json",
        ],
        &dir,
    );
    let out = dir.join("out/static");
    let reference = Grid::read(&out.join("reference.vtu"));
    let g = Grid::read(&out.join("static.vtu"));
    // 9 nodes x (leading edge, trailing edge, reference axis); a quad and a line per element.
    assert_eq!(reference.points.len(), 27);
    assert_eq!(g.cells.len(), 16);
    assert_eq!(g.types.iter().filter(|t| **t == CellType::Quad).count(), 8);
    assert_eq!(g.types.iter().filter(|t| **t == CellType::Line).count(), 8);
    assert_warp_reproduces(&out, &reference, "static.vtu");
    // Undeformed: the leading edge 0.3 m ahead of the reference axis along b2 = a2 (the
    // deck's reference_axis = 0.3 of the 1 m chord), the trailing edge 0.7 m behind.
    for j in 0..9 {
        let x = 2.0 * j as f64; // 16 m in 8 equal elements
        let (le, te, axis) = (
            reference.points[3 * j],
            reference.points[3 * j + 1],
            reference.points[3 * j + 2],
        );
        assert!((axis[0] - x).abs() < 1e-12 && axis[1] == 0.0 && axis[2] == 0.0);
        assert!(norm(sub(le, [x, 0.3, 0.0])) < 1e-15, "{le:?}");
        assert!(norm(sub(te, [x, -0.7, 0.0])) < 1e-15, "{te:?}");
    }
    // The sections turn rigidly: the deformed ribbon is 1 m wide everywhere, and the
    // leading edge stays 0.3 m from the reference axis.
    for j in 0..9 {
        let (le, te, axis) = (g.points[3 * j], g.points[3 * j + 1], g.points[3 * j + 2]);
        assert!((norm(sub(le, te)) - 1.0).abs() < 1e-12);
        assert!((norm(sub(le, axis)) - 0.3).abs() < 1e-12);
    }
    assert!(g.cell("chord_m").iter().all(|&c| c == 1.0));
    // The tip's reference-axis point moves by the tip displacement of the JSON, and turns by
    // its rotation vector (the same numbers, written losslessly).
    let tip = v["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["point"] == "tip")
        .unwrap();
    let json3 = |key: &str| -> [f64; 3] { std::array::from_fn(|k| tip[key][k].as_f64().unwrap()) };
    assert_eq!(g.point("displacement")[26], json3("displacement"));
    assert_eq!(g.point("rotation")[26], json3("rotation_vector"));
    // The tip twisted nose up under the 5 N m moment: its leading edge rose.
    assert!(g.points[24][2] > g.points[26][2] + 1e-3);
    // Forces and moments per element are those of elements.csv (B components), cell by cell.
    let csv = std::fs::read_to_string(out.join("elements.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let (force, moment, element) = (g.cell("force_B"), g.cell("moment_B"), g.cell("element"));
    for (c, &e) in element.iter().enumerate() {
        let row = &rows[e as usize];
        assert_eq!(&force[3 * c..3 * c + 3], &row[1..4]);
        assert_eq!(&moment[3 * c..3 * c + 3], &row[4..7]);
    }
    assert_eq!(
        collection(&out.join("static.pvd")),
        vec![(0.0, "static.vtu".to_string())]
    );
}

#[test]
fn modes_are_animated_over_one_period_at_a_tenth_of_the_span() {
    let dir = temp_dir("modes");
    let v = flexwing_json(&["modes", "--count", "2", "--vtk", "--json"], &dir);
    let out = dir.join("out/modes");
    let reference = Grid::read(&out.join("reference.vtu"));
    for (m, mode) in v["modes"].as_array().unwrap().iter().enumerate() {
        let omega = mode["frequency_rad_s"].as_f64().unwrap();
        let frames = collection(&out.join(format!("mode{:02}.pvd", m + 1)));
        // 24 phases over one period 2π/ω, at increasing times.
        assert_eq!(frames.len(), 24);
        for (k, (t, file)) in frames.iter().enumerate() {
            assert_eq!(file, &format!("mode{:02}_{k:02}.vtu", m + 1));
            let expected = 2.0 * std::f64::consts::PI * k as f64 / 24.0 / omega;
            assert!(
                (t - expected).abs() < 1e-12 * (1.0 + expected),
                "{t} {expected}"
            );
            assert_eq!(field(&out.join(file), "TimeValue"), vec![*t]);
            assert_warp_reproduces(&out, &reference, file);
        }
        assert!(frames.windows(2).all(|w| w[1].0 > w[0].0));
    }
    // Mode 1, first flatwise bending (2.247 rad/s, paper Table 2): scaled to a tip amplitude
    // of a tenth of the 16 m span (its tip slope, about 1.4 u/L = 0.14 rad, is below the
    // 0.35 rad rotation limit). The frames sample the period every 15°, so the largest tip
    // displacement among them is within cos(7.5°) of the amplitude.
    assert_eq!(v["modes"][0]["kind"], "flatwise");
    let file = out.join("mode01_00.vtu");
    let peak = field(&file, "peak_displacement_m")[0];
    assert!((peak - 1.6).abs() < 1e-12, "{peak}");
    let rotation = field(&file, "peak_rotation")[0];
    assert!(rotation > 0.1 && rotation < 0.35, "{rotation}");
    let tip = (0..24)
        .map(|k| {
            let g = Grid::read(&out.join(format!("mode01_{k:02}.vtu")));
            norm(g.point("displacement")[26])
        })
        .fold(0.0_f64, f64::max);
    assert!(
        tip <= 1.6 + 1e-12 && tip >= 1.6 * (7.5_f64.to_radians()).cos() - 1e-12,
        "{tip}"
    );
}

#[test]
fn flutter_writes_the_mode_at_each_crossing() {
    let dir = temp_dir("flutter");
    let v = flexwing_json(
        &[
            "flutter", "--linear", "--json", "--speeds", "25:40:1", "--modes", "4", "--vtk",
        ],
        &dir,
    );
    let out = dir.join("out/flutter");
    let reference = Grid::read(&out.join("reference.vtu"));
    let crossings = v["crossings"].as_array().unwrap();
    let k = crossings
        .iter()
        .position(|c| c["kind"] == "flutter" && c["onset"] == true)
        .unwrap();
    let file = |p: usize| out.join(format!("crossing{:02}_{p:02}.vtu", k + 1));
    let frames = collection(&out.join(format!("crossing{:02}.pvd", k + 1)));
    assert_eq!(frames.len(), 24);
    // The linear flutter onset of the Patil wing: 32.21 m/s at 22.61 rad/s (paper Table 3),
    // solved directly; the frames span one period of that frequency.
    let speed = field(&file(0), "speed_m_s")[0];
    let omega = field(&file(0), "frequency_rad_s")[0];
    assert!((speed - 32.21).abs() < 0.16, "{speed}");
    assert!((omega - 22.61).abs() < 0.2, "{omega}");
    let last = frames[23].0;
    let expected = 2.0 * std::f64::consts::PI * 23.0 / 24.0 / omega;
    assert!((last - expected).abs() < 1e-12, "{last} {expected}");
    for (_, f) in &frames {
        assert_warp_reproduces(&out, &reference, f);
    }
    // Every crossing has its collection.
    for c in 0..crossings.len() {
        assert!(out.join(format!("crossing{:02}.pvd", c + 1)).exists());
    }
}

#[test]
fn simulate_writes_a_frame_every_k_steps_and_rejects_zero() {
    let dir = temp_dir("simulate");
    let v = flexwing_json(
        &[
            "simulate",
            "--speed",
            "20",
            "--dt",
            "0.01",
            "--steps",
            "20",
            "--vtk",
            "--vtk-every",
            "5",
            "--json",
        ],
        &dir,
    );
    assert_eq!(v["steps_done"], 20);
    let out = dir.join("out/simulate");
    let reference = Grid::read(&out.join("reference.vtu"));
    let frames = collection(&out.join("simulate.pvd"));
    // Steps 0, 5, 10, 15, 20 of 10 ms.
    assert_eq!(frames.len(), 5);
    for (k, (t, f)) in frames.iter().enumerate() {
        assert_eq!(f, &format!("simulate_{k:06}.vtu"));
        assert!((t - 0.05 * k as f64).abs() < 1e-12, "{t}");
        assert_eq!(field(&out.join(f), "TimeValue"), vec![*t]);
        assert_warp_reproduces(&out, &reference, f);
    }
    // The release moves the element unknowns only; the nodes (algebraic) follow in the first
    // step: frame 0 has the steady (undeformed) nodes, frame 1 (t = 0.05 s) the tip near the
    // 0.01 m of the release (history.csv: 0.0093 m after 10 ms).
    let tip = |f: &str| norm(Grid::read(&out.join(f)).point("displacement")[26]);
    assert_eq!(tip("simulate_000000.vtu"), 0.0);
    assert!(
        tip("simulate_000001.vtu") > 1e-3,
        "{}",
        tip("simulate_000001.vtu")
    );

    let bad = flexwing(&["simulate", "--vtk", "--vtk-every", "0"], &dir);
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--vtk-every: the interval"), "{err}");
    let bad = flexwing(&["simulate", "--vtk-every", "5"], &dir);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--vtk"), "{err}");
}
