//! `flexwing trim` and `flexwing flight-modes`: the free-flying aircraft (issue 9).

use anyhow::{bail, Context, Result};
use flexwing::analysis::flight::{FlightMode, FreeFlight, TrimSweep};
use flexwing::deck::{self, Deck};
use flexwing::model::Model;
use flexwing::system::Inputs;
use serde_json::json;

use crate::commands::{check_memory, emit, num, out_dir, read_deck};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::{DeckArgs, FlightModesArgs, TrimArgs};

/// A free-flying deck with its model and both systems.
pub struct LoadedAircraft {
    pub deck: Deck,
    pub model: Model,
    pub flight: FreeFlight,
}

/// Read the deck (default: the built-in Patil aircraft) and load it ([`aircraft_from`]).
pub fn load_aircraft(args: &DeckArgs) -> Result<LoadedAircraft> {
    let builtin = (deck::PATIL_AIRCRAFT, deck::PATIL_AIRCRAFT_NAME);
    aircraft_from(read_deck(args, builtin)?, args)
}

/// Check the memory, build the model, check it flies free, build both systems.
pub fn aircraft_from(deck: Deck, args: &DeckArgs) -> Result<LoadedAircraft> {
    check_memory(&deck)?;
    let model = deck.to_model()?;
    if model.trim.is_none() {
        bail!(
            "{}: the model has no [trim]: trim and flight modes need a free-flying aircraft \
             (no clamped support, a [trim] table naming the reference point and three controls)",
            deck.file_name()
        );
    }
    let mut options = deck.system_options(true);
    options.bending_correction &= !args.plain_element;
    let flight = FreeFlight::new(&model, &options)
        .with_context(|| format!("{}: cannot assemble the aircraft", deck.file_name()))?;
    Ok(LoadedAircraft {
        deck,
        model,
        flight,
    })
}

/// The speeds of `--speeds FROM:TO:STEP`, or the deck's flight speed.
fn speeds_of(spec: &Option<String>, base: &Inputs) -> Result<Vec<f64>> {
    match spec {
        Some(s) => crate::flutter_cmd::parse_speeds(s),
        None => Ok(vec![base.flight.speed()]),
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.4}"))
}

pub fn run_trim(args: &TrimArgs) -> Result<()> {
    let l = load_aircraft(&args.deck)?;
    let base = l.flight.trim_system.operating_point().clone();
    let speeds = speeds_of(&args.speeds, &base)?;
    let sweep = l
        .flight
        .sweep(&l.model, &base, &speeds, &l.deck.steady_params());
    let dir = out_dir(&args.deck.out, "trim")?;
    write_trim_files(&dir, &sweep)?;
    table::commit_outputs()?;
    if args.deck.json {
        let out = json!({
            "deck": l.deck.file_name(),
            "output_folder": dir.display().to_string(),
            "points": sweep.points,
            "failures": sweep.failures,
        });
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

/// The classical check (theory §10.2) of an aircraft: the rigid aircraft's quasi-steady trim, its
/// stability derivatives and 4x4 longitudinal model, and the rigid-body model with the same
/// section loads and the apparent mass. None if the model has no "elevator" and "thrust".
fn rigid_reference(model: &Model, speed: f64) -> Option<serde_json::Value> {
    use flexwing::aircraft::rigid;
    let mut flight = rigid::SteadyFlight::from_model(model);
    flight.speed = speed;
    let check = rigid::classical_check(model, &flight, "elevator", "thrust").ok()?;
    let (strip, lon, con) = (&check.strip_trim, &check.longitudinal, &check.consistent);
    let pair = |w: f64, z: f64| json!({"frequency_rad_s": w, "damping_ratio": z});
    Some(json!({
        "trim": {"alpha_deg": strip.alpha.to_degrees(), "elevator_deg": strip.elevator.to_degrees(), "thrust_n": strip.thrust},
        "derivatives": lon.derivatives,
        "four_by_four": {
            "phugoid": pair(lon.phugoid.omega_n, lon.phugoid.zeta),
            "short_period": pair(lon.short_period.omega_n, lon.short_period.zeta),
        },
        "same_loads_rigid_body": {
            "phugoid": pair(con.phugoid.omega_n, con.phugoid.zeta),
            "short_period": pair(con.short_period.omega_n, con.short_period.zeta),
        },
    }))
}

/// Text of [`rigid_reference`].
fn rigid_reference_text(r: &serde_json::Value) -> String {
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

/// The JSON of one classified root.
pub fn mode_json(m: &FlightMode) -> serde_json::Value {
    json!({
        "name": m.name.name(),
        "frequency_rad_s": m.frequency_rad_s,
        "damping_ratio": m.damping_ratio,
        "eigenvalue": {"re": m.eigenvalue.re, "im": m.eigenvalue.im},
        "description": m.description,
        "rigid_fraction": m.rigid_fraction,
    })
}

pub fn run_flight_modes(args: &FlightModesArgs) -> Result<()> {
    let l = load_aircraft(&args.deck)?;
    let mut base = l.flight.trim_system.operating_point().clone();
    if let Some(u) = args.speed {
        base = base.at_speed(u);
    }
    let speeds = speeds_of(&args.speeds, &base)?;
    let sweep = l
        .flight
        .sweep(&l.model, &base, &speeds, &l.deck.steady_params());
    let dir = out_dir(&args.deck.out, "flight-modes")?;
    let mut all = Vec::new();
    let mut failures: Vec<serde_json::Value> = sweep.failures.iter().map(|f| json!(f)).collect();
    for (p, t) in sweep.points.iter().zip(&sweep.states) {
        match l.flight.flight_modes(t, args.count) {
            Ok(ms) => all.push((p.clone(), ms)),
            Err(e) => failures.push(json!({"speed_m_s": p.speed_m_s, "error": e.to_string()})),
        }
    }
    let mut rows = Vec::new();
    for (p, ms) in &all {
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
        let points: Vec<serde_json::Value> = all
            .iter()
            .map(|(p, ms)| {
                json!({
                    "trim": p,
                    "modes": ms.iter().map(mode_json).collect::<Vec<_>>(),
                    "rigid_aircraft": rigid_reference(&l.model, p.speed_m_s),
                })
            })
            .collect();
        let out = if points.len() == 1 && args.speeds.is_none() {
            let mut one = points[0].clone();
            one["deck"] = json!(l.deck.file_name());
            one["output_folder"] = json!(dir.display().to_string());
            one["failures"] = json!(failures);
            one
        } else {
            json!({
                "deck": l.deck.file_name(),
                "output_folder": dir.display().to_string(),
                "points": points,
                "failures": failures,
            })
        };
        emit(&format!("{}\n", serde_json::to_string_pretty(&out)?))?;
    } else {
        let mut text = format!("{} ({}): flight modes\n", l.model.title, l.deck.file_name());
        for (p, ms) in &all {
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
            if let Some(r) = rigid_reference(&l.model, p.speed_m_s) {
                text.push_str(&rigid_reference_text(&r));
            }
        }
        for f in &failures {
            text.push_str(&format!("FAILED: {f}\n"));
        }
        text.push_str(&format!("wrote {}\n", dir.display()));
        emit(&text)?;
    }
    if all.is_empty() {
        bail!("no speed was trimmed and analysed");
    }
    Ok(())
}
