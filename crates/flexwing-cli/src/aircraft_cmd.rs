//! `flexwing trim` and `flexwing flight-modes`: the free-flying aircraft (issue 9).

use anyhow::{bail, Result};
use flexwing::analysis::flight::TrimSweep;
use flexwing::deck::{self, Deck};
use flexwing::jobs;
use serde_json::json;

use crate::commands::{check_memory, emit, num, out_dir, read_deck};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::{DeckArgs, FlightModesArgs, TrimArgs};

/// A free-flying deck with its model and both systems ([`jobs::LoadedAircraft`]).
pub use flexwing::jobs::LoadedAircraft;

/// Read the deck (default: the built-in Patil aircraft) and load it ([`aircraft_from`]).
pub fn load_aircraft(args: &DeckArgs) -> Result<LoadedAircraft> {
    let builtin = (deck::PATIL_AIRCRAFT, deck::PATIL_AIRCRAFT_NAME);
    aircraft_from(read_deck(args, builtin)?, args)
}

/// Check the memory, then build the model, check it flies free, build both systems
/// ([`jobs::load_aircraft`]).
pub fn aircraft_from(deck: Deck, args: &DeckArgs) -> Result<LoadedAircraft> {
    check_memory(&deck)?;
    Ok(jobs::load_aircraft(deck, args.plain_element)?)
}

/// The speeds of `--speeds FROM:TO:STEP` (`None`: the deck's flight speed).
fn speeds_of(spec: &Option<String>) -> Result<Option<Vec<f64>>> {
    spec.as_deref()
        .map(crate::flutter_cmd::parse_speeds)
        .transpose()
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.4}"))
}

pub fn run_trim(args: &TrimArgs) -> Result<()> {
    let l = load_aircraft(&args.deck)?;
    let speeds = speeds_of(&args.speeds)?;
    let run = jobs::trim_analysis(&l, speeds.as_deref());
    let sweep = &run.sweep;
    let dir = out_dir(&args.deck.out, "trim")?;
    write_trim_files(&dir, sweep)?;
    table::commit_outputs()?;
    if args.deck.json {
        let mut out = serde_json::to_value(&run.output)?;
        out["output_folder"] = json!(dir.display().to_string());
        emit(&format!("{}\n", serde_json::to_string_pretty(&out)?))?;
    } else {
        let mut text = format!("{} ({}): trim\n", l.model.title, l.deck.file_name());
        let rows: Vec<Vec<String>> = sweep
            .points
            .iter()
            .map(|p| {
                let tip = p.tip_displacement.unwrap_or([f64::NAN; 3]);
                vec![
                    num(p.speed_m_s),
                    format!("{:.4}", p.root_aoa_deg),
                    p.elevator_deg.map_or("-".into(), |v| format!("{v:.4}")),
                    opt(p.thrust_n),
                    format!("{:.4}", tip[2]),
                    p.iterations.to_string(),
                ]
            })
            .collect();
        text.push_str(&table::markdown_table(
            &[
                "speed [m/s]",
                "root AoA [deg]",
                "elevator [deg]",
                "thrust [N]",
                "tip u3 [m]",
                "Newton its",
            ],
            &rows,
        ));
        for f in &sweep.failures {
            text.push_str(&format!(
                "FAILED at {} m/s: {}\n",
                num(f.speed_m_s),
                f.error
            ));
        }
        text.push_str(&format!("wrote {}\n", dir.display()));
        emit(&text)?;
    }
    if sweep.points.is_empty() {
        bail!("no speed trimmed");
    }
    Ok(())
}

/// trim.csv and the trim angle against speed.
pub fn write_trim_files(dir: &std::path::Path, sweep: &TrimSweep) -> Result<()> {
    let rows: Vec<Vec<f64>> = sweep
        .points
        .iter()
        .map(|p| {
            let tip = p.tip_displacement.unwrap_or([f64::NAN; 3]);
            vec![
                p.speed_m_s,
                p.root_aoa_deg,
                p.elevator_deg.unwrap_or(f64::NAN),
                p.thrust_n.unwrap_or(f64::NAN),
                tip[0],
                tip[1],
                tip[2],
            ]
        })
        .collect();
    table::write_csv(
        &dir.join("trim.csv"),
        &[
            "speed_m_s",
            "root_aoa_deg",
            "elevator_deg",
            "thrust_n",
            "tip_u1",
            "tip_u2",
            "tip_u3",
        ],
        &rows,
    )?;
    let chart = Chart::new(
        "trim angle of attack",
        "speed [m/s]",
        "root angle of attack [deg]",
    )
    .with_series(Series::new(
        "trim",
        sweep
            .points
            .iter()
            .map(|p| (p.speed_m_s, p.root_aoa_deg))
            .collect(),
        Style::LinePoints,
    ));
    plot::draw_png_svg(dir, "trim", &chart)
}

/// Text of [`rigid_reference`].
fn rigid_reference_text(r: &jobs::RigidAircraftReport) -> String {
    let r = &serde_json::to_value(r).expect("a report serialises");
    let d = &r["derivatives"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let mut t = format!(
        "rigid-aircraft reference (theory §10.2, strip-theory trim at alpha {:.3} deg): \
         Z_alpha {:.2} m/s^2, M_alpha {:.3} 1/s^2, M_q {:.3} 1/s, Z_u {:.4} 1/s, X_u {:.5} 1/s\n",
        f(&r["trim"]["alpha_deg"]),
        f(&d["z_alpha"]),
        f(&d["m_alpha"]),
        f(&d["m_q"]),
        f(&d["z_u"]),
        f(&d["x_u"])
    );
    for (label, key) in [
        ("4x4 longitudinal model", "four_by_four"),
        (
            "rigid body, same quasi-steady loads and apparent mass",
            "same_loads_rigid_body",
        ),
    ] {
        let m = &r[key];
        t.push_str(&format!(
            "  {label}: phugoid {:.4} rad/s, damping {:.4}; short period {:.4} rad/s, damping {:.4}\n",
            f(&m["phugoid"]["frequency_rad_s"]),
            f(&m["phugoid"]["damping_ratio"]),
            f(&m["short_period"]["frequency_rad_s"]),
            f(&m["short_period"]["damping_ratio"])
        ));
    }
    t
}

pub fn run_flight_modes(args: &FlightModesArgs) -> Result<()> {
    let l = load_aircraft(&args.deck)?;
    let speeds = match (args.speed, speeds_of(&args.speeds)?) {
        (_, Some(range)) => Some(range),
        (Some(u), None) => Some(vec![u]),
        (None, None) => None,
    };
    let single = args.speeds.is_none();
    let run = jobs::flight_modes_analysis(&l, speeds.as_deref(), args.count, single);
    let all = &run.points;
    let dir = out_dir(&args.deck.out, "flight-modes")?;
    let mut rows = Vec::new();
    for (p, ms) in all {
        for m in ms {
            rows.push(vec![
                p.speed_m_s.to_string(),
                m.name.name().to_string(),
                m.eigenvalue.re.to_string(),
                m.eigenvalue.im.to_string(),
                m.frequency_rad_s.to_string(),
                m.damping_ratio.to_string(),
            ]);
        }
    }
    table::write_csv_strings(
        &dir.join("flight_modes.csv"),
        &[
            "speed_m_s",
            "name",
            "re",
            "im",
            "frequency_rad_s",
            "damping_ratio",
        ],
        &rows,
    )?;
    let mut chart = Chart::new("flight-dynamics roots", "Re s [1/s]", "Im s [rad/s]");
    for kind in [
        "phugoid",
        "short_period",
        "dutch_roll",
        "roll",
        "spiral",
        "elastic",
    ] {
        let pts: Vec<(f64, f64)> = all
            .iter()
            .flat_map(|(_, ms)| ms.iter())
            .filter(|m| m.name.name() == kind)
            .map(|m| (m.eigenvalue.re, m.eigenvalue.im))
            .collect();
        if !pts.is_empty() {
            chart.series.push(Series::new(kind, pts, Style::Points));
        }
    }
    plot::draw_png_svg(&dir, "roots", &chart)?;
    table::commit_outputs()?;
    if args.deck.json {
        let mut out = serde_json::to_value(&run.output)?;
        out["output_folder"] = json!(dir.display().to_string());
        emit(&format!("{}\n", serde_json::to_string_pretty(&out)?))?;
    } else {
        let mut text = format!("{} ({}): flight modes\n", l.model.title, l.deck.file_name());
        for (p, ms) in all {
            text.push_str(&format!(
                "\ntrim at {} m/s: root angle of attack {:.4} deg, elevator {} deg, thrust {} N\n",
                num(p.speed_m_s),
                p.root_aoa_deg,
                p.elevator_deg.map_or("-".into(), |v| format!("{v:.4}")),
                opt(p.thrust_n)
            ));
            let rows: Vec<Vec<String>> = ms
                .iter()
                .filter(|m| args.all || m.name.name() != "aero")
                .map(|m| {
                    vec![
                        m.name.name().to_string(),
                        format!("{:.5} {:+.5}i", m.eigenvalue.re, m.eigenvalue.im),
                        format!("{:.4}", m.frequency_rad_s),
                        format!("{:.4}", m.damping_ratio),
                        m.description.clone(),
                    ]
                })
                .collect();
            text.push_str(&table::markdown_table(
                &["root", "s [1/s]", "|s| [rad/s]", "damping", "eigenvector"],
                &rows,
            ));
            if let Some(r) = jobs::rigid_reference(&l.model, p.speed_m_s) {
                text.push_str(&rigid_reference_text(&r));
            }
        }
        for f in run.output.failures() {
            text.push_str(&format!(
                "FAILED: {}\n",
                serde_json::to_string(f).expect("a report serialises")
            ));
        }
        text.push_str(&format!("wrote {}\n", dir.display()));
        emit(&text)?;
    }
    if all.is_empty() {
        bail!("no speed was trimmed and analysed");
    }
    Ok(())
}
