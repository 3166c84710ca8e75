//! `flexwing static` and `flexwing modes`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use flexwing::deck::{self, Deck};
use flexwing::model::Model;
use flexwing::modes::{self, Mode};
use flexwing::report::{ModeReport, StaticReport};
use flexwing::static_solve::{self, SteadySolution};
use flexwing::system::System;
use serde_json::json;

use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::{DeckArgs, ModesArgs, StaticArgs};

/// A loaded deck with its model and system.
pub struct Loaded {
    pub deck: Deck,
    pub model: Model,
    pub system: System,
}

/// Read the deck (or the built-in wing), apply the `--set` overrides and then the typed edits
/// of `edit` (e.g. the value of `--alpha`), build the model (checking the deck, once) and the
/// system.
pub fn load_with(
    args: &DeckArgs,
    aerodynamics: bool,
    edit: impl FnOnce(&mut Deck),
) -> Result<Loaded> {
    let mut deck = match &args.deck {
        Some(p) => deck::read_file(p, &args.overrides)?,
        None => deck::read_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &args.overrides)?,
    };
    edit(&mut deck);
    let model = deck.to_model()?;
    let mut options = deck.system_options(aerodynamics);
    options.bending_correction &= !args.plain_element;
    let system = System::with_options(&model, &options)
        .with_context(|| format!("{}: cannot assemble the model", deck.file_name()))?;
    Ok(Loaded {
        deck,
        model,
        system,
    })
}

/// [`load_with`] without edits.
pub fn load(args: &DeckArgs, aerodynamics: bool) -> Result<Loaded> {
    load_with(args, aerodynamics, |_| {})
}

pub fn out_dir(given: &Option<PathBuf>, command: &str) -> Result<PathBuf> {
    let dir = given
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(command));
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    Ok(dir)
}

pub fn solve_static(l: &Loaded) -> Result<SteadySolution> {
    static_solve::solve(&l.system, &l.deck.steady_params(), None)
        .with_context(|| format!("{}: static solution failed", l.deck.file_name()))
}

/// Node table: index, name, undeformed position, displacement, rotation parameters.
fn node_rows(l: &Loaded, x: &[f64]) -> Vec<Vec<f64>> {
    (0..l.system.n_nodes())
        .map(|j| {
            let p = l.system.node_positions()[j];
            let s = l.system.node_state(x, j);
            vec![
                j as f64, p[0], p[1], p[2], s.u[0], s.u[1], s.u[2], s.theta[0], s.theta[1],
                s.theta[2],
            ]
        })
        .collect()
}

/// Deformed and undeformed shape in the x1-x3 and x1-x2 planes.
fn shape_charts(l: &Loaded, x: &[f64], title: &str) -> Vec<Chart> {
    let und = l.system.node_positions();
    let def = l.system.deformed_nodes(x);
    let mut side = Chart::new(format!("{title}: side view"), "", "x3 [m]");
    let mut top = Chart::new("top view", "x1 [m]", "x2 [m]");
    for m in &l.model.members {
        let pick = |pts: &[nalgebra::Vector3<f64>], a: usize, b: usize| {
            m.nodes
                .iter()
                .map(|&j| (pts[j][a], pts[j][b]))
                .collect::<Vec<_>>()
        };
        side.series.push(Series::new(
            format!("{} undeformed", m.name),
            pick(und, 0, 2),
            Style::Dashed,
        ));
        side.series.push(Series::new(
            format!("{} deformed", m.name),
            pick(&def, 0, 2),
            Style::LinePoints,
        ));
        top.series.push(Series::new(
            format!("{} undeformed", m.name),
            pick(und, 0, 1),
            Style::Dashed,
        ));
        top.series.push(Series::new(
            format!("{} deformed", m.name),
            pick(&def, 0, 1),
            Style::LinePoints,
        ));
    }
    let named: Vec<usize> = l
        .model
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.name.is_some())
        .map(|(j, _)| j)
        .collect();
    side.series.push(Series::new(
        "key points",
        named.iter().map(|&j| (def[j][0], def[j][2])).collect(),
        Style::Points,
    ));
    vec![side, top]
}

pub fn run_static(args: &StaticArgs) -> Result<()> {
    let l = load(&args.deck, true)?;
    let sol = solve_static(&l)?;
    let dir = out_dir(&args.deck.out, "static")?;
    let header = [
        "node", "x1", "x2", "x3", "u1", "u2", "u3", "theta1", "theta2", "theta3",
    ];
    table::write_csv(&dir.join("nodes.csv"), &header, &node_rows(&l, &sol.x))?;
    let el_rows: Vec<Vec<f64>> = (0..l.system.n_elements())
        .map(|e| {
            let s = l.system.element_state(&sol.x, e);
            let mut r = vec![e as f64];
            r.extend(s.force.iter().chain(s.moment.iter()));
            r
        })
        .collect();
    table::write_csv(
        &dir.join("elements.csv"),
        &["element", "F1", "F2", "F3", "M1", "M2", "M3"],
        &el_rows,
    )?;
    plot::draw_stacked(
        &dir.join("shape.png"),
        &l.model.title,
        &shape_charts(&l, &sol.x, "static shape"),
    )?;
    let tips: Vec<(String, usize)> = l
        .model
        .nodes
        .iter()
        .enumerate()
        .filter_map(|(j, n)| n.name.clone().map(|nm| (nm, j)))
        .collect();
    if args.deck.json {
        let mut out = serde_json::to_value(StaticReport::new(&l.model, &l.system, &sol))?;
        out["deck"] = json!(l.deck.file_name());
        out["output_folder"] = json!(dir);
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("{} ({})", l.model.title, l.deck.file_name());
        println!(
            "static equilibrium: converged in {} Newton iterations, scaled residual {:.2e}, {} unknowns",
            sol.iterations,
            sol.residual_norm,
            l.system.len()
        );
        let rows: Vec<Vec<String>> = tips
            .iter()
            .map(|(nm, j)| {
                let u = l.system.node_state(&sol.x, *j).u;
                vec![
                    nm.clone(),
                    format!("{:.6}", u[0]),
                    format!("{:.6}", u[1]),
                    format!("{:.6}", u[2]),
                ]
            })
            .collect();
        print!(
            "{}",
            table::markdown_table(&["point", "u1 [m]", "u2 [m]", "u3 [m]"], &rows)
        );
        println!("wrote {}", dir.display());
    }
    Ok(())
}

/// Mode-shape panels along the members: flatwise (u3), edgewise (u2) and twist (theta1) per mode.
fn mode_charts(l: &Loaded, ms: &[Mode]) -> Vec<Chart> {
    let mut charts = vec![
        Chart::new("flatwise displacement u3", "", "u3 (normalised)"),
        Chart::new("edgewise displacement u2", "", "u2 (normalised)"),
        Chart::new("twist theta1", "x1 [m]", "theta1 (normalised)"),
    ];
    for (k, m) in ms.iter().enumerate() {
        for mem in &l.model.members {
            let pts = |c: usize| {
                mem.nodes
                    .iter()
                    .map(|&j| (l.system.node_positions()[j][0], m.node_shapes[j][c]))
                    .collect::<Vec<_>>()
            };
            let label = format!("{} {:.2} rad/s {}", k + 1, m.frequency, m.kind.name());
            for (chart, c) in charts.iter_mut().zip([2, 1, 3]) {
                chart
                    .series
                    .push(Series::new(label.clone(), pts(c), Style::Line));
            }
        }
    }
    charts
}

pub fn run_modes(args: &ModesArgs) -> Result<()> {
    let l = load(&args.deck, args.aero)?;
    let (x, state) = if args.deformed {
        (solve_static(&l)?.x, "deformed static equilibrium")
    } else {
        (l.system.initial_state(), "undeformed state")
    };
    let ms = modes::modes(&l.system, &x, args.count).context("modal solution failed")?;
    let dir = out_dir(&args.deck.out, "modes")?;
    write_modes(&dir, &l, &ms)?;
    if args.deck.json {
        let out = json!({"deck": l.deck.file_name(), "about": state, "unknowns": l.system.len(), "modes": ModeReport::list(&ms), "output_folder": dir});
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{} ({}), modes about the {state}",
            l.model.title,
            l.deck.file_name()
        );
        let rows: Vec<Vec<String>> = ms
            .iter()
            .enumerate()
            .map(|(k, m)| {
                vec![
                    (k + 1).to_string(),
                    format!("{:.4}", m.frequency),
                    format!("{:.4}", m.frequency / (2.0 * std::f64::consts::PI)),
                    modes::describe_participation(&m.participation),
                ]
            })
            .collect();
        print!(
            "{}",
            table::markdown_table(&["mode", "omega [rad/s]", "f [Hz]", "kind"], &rows)
        );
        println!("wrote {}", dir.display());
    }
    Ok(())
}

fn write_modes(dir: &Path, l: &Loaded, ms: &[Mode]) -> Result<()> {
    let rows: Vec<Vec<String>> = ms
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let mut r = vec![
                (k + 1).to_string(),
                format!("{}", m.frequency),
                format!("{}", m.eigenvalue.re),
                m.kind.name().into(),
            ];
            r.extend(m.participation.iter().map(|p| format!("{p}")));
            r
        })
        .collect();
    table::write_csv_strings(
        &dir.join("modes.csv"),
        &[
            "mode",
            "omega_rad_s",
            "real_part_1_s",
            "kind",
            "flatwise",
            "edgewise",
            "torsion",
            "axial",
        ],
        &rows,
    )?;
    let mut shape_rows = Vec::new();
    for (k, m) in ms.iter().enumerate() {
        for (j, s) in m.node_shapes.iter().enumerate() {
            let p = l.system.node_positions()[j];
            let mut r = vec![(k + 1) as f64, j as f64, p[0], p[1], p[2]];
            r.extend_from_slice(s);
            shape_rows.push(r);
        }
    }
    table::write_csv(
        &dir.join("shapes.csv"),
        &[
            "mode", "node", "x1", "x2", "x3", "u1", "u2", "u3", "theta1", "theta2", "theta3",
        ],
        &shape_rows,
    )?;
    plot::draw_stacked(
        &dir.join("modes.png"),
        &format!("{}: mode shapes", l.model.title),
        &mode_charts(l, ms),
    )?;
    Ok(())
}
