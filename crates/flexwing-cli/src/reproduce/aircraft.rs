//! The complete aircraft (issue 9): Table 4 (rigid-aircraft flight dynamics), Fig. 10 (trim angle
//! against speed), Fig. 11 (the deformed wing at the 25 m/s trim), Fig. 13 (flight-dynamics
//! roots of the rigid, stiffened and flexible aircraft).

use super::*;
use crate::commands::num;
use flexwing::aircraft::rigid::{self, LongitudinalOptions, SteadyFlight};
use flexwing::flight::{first_of, FlightMode, FlightModeKind, FreeFlight, TrimSweep};
use flexwing::static_solve::SteadyParams;

/// Paper Table 4, "Present analysis": phugoid ω_n [rad/s], ζ; short period ω_n [rad/s], ζ.
const PAPER_TABLE4: [f64; 4] = [0.320, 0.0702, 5.47, 0.910];
/// Paper Table 4, "Analysis of Ref. 18" (Roskam's rigid-aircraft formulas).
const ROSKAM_TABLE4: [f64; 4] = [0.319, 0.0709, 5.67, 0.905];
/// Stiffness factor of the "rigid" aircraft (theory.md §10.2: flexibility x1e-4).
const RIGID: f64 = 1e4;
/// Stiffness factor of the paper's "stiffened" aircraft (five times the wing stiffness).
const STIFFENED: f64 = 5.0;
/// Every lifting member of the built-in aircraft.
const LIFTING: [&str; 4] = ["left_wing", "right_wing", "htail", "vtail"];

fn aircraft_deck(stiffness: f64, quasi_steady: bool) -> Result<deck::Deck> {
    let mut sets = vec![format!("structure.stiffness_factor={stiffness}")];
    if quasi_steady {
        sets.extend(
            LIFTING
                .iter()
                .map(|m| format!("members.{m}.aero.inflow_states=0")),
        );
    }
    Ok(deck::read_str(
        deck::PATIL_AIRCRAFT,
        deck::PATIL_AIRCRAFT_NAME,
        &sets,
    )?)
}

struct Aircraft {
    model: Model,
    flight: FreeFlight,
    params: SteadyParams,
}

fn aircraft(stiffness: f64, quasi_steady: bool) -> Result<Aircraft> {
    let d = aircraft_deck(stiffness, quasi_steady)?;
    let model = d.to_model()?;
    let flight = FreeFlight::new(&model, &d.system_options(true))?;
    Ok(Aircraft {
        model,
        flight,
        params: d.steady_params(),
    })
}

impl Aircraft {
    fn trim_at(&self, speed: f64) -> Result<flexwing::trim::TrimSolution> {
        let inputs = self.flight.trim_system.operating_point().at_speed(speed);
        Ok(self.flight.trim(&inputs, &self.params, None)?)
    }
    fn sweep(&self, speeds: &[f64]) -> TrimSweep {
        let base = self.flight.trim_system.operating_point().clone();
        self.flight.sweep(&self.model, &base, speeds, &self.params)
    }
}

fn pair(modes: &[FlightMode], kind: FlightModeKind) -> Result<[f64; 2]> {
    let m = first_of(modes, kind).with_context(|| format!("no {} root found", kind.name()))?;
    Ok([m.frequency_rad_s, m.damping_ratio])
}

pub(super) fn table4(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let speed = 25.0;
    let mut rows_json = Vec::new();
    let mut cases: Vec<(String, [f64; 4])> = Vec::new();
    for (label, quasi) in [
        ("flexwing, free flight, Peters inflow (6 states)", false),
        ("flexwing, free flight, quasi-steady airloads", true),
    ] {
        let a = aircraft(RIGID, quasi)?;
        let t = a.trim_at(speed)?;
        let modes = a.flight.flight_modes(&t, 40)?;
        let ph = pair(&modes, FlightModeKind::Phugoid)?;
        let sp = pair(&modes, FlightModeKind::ShortPeriod)?;
        cases.push((label.to_string(), [ph[0], ph[1], sp[0], sp[1]]));
    }
    // The classical 4x4 (theory.md §10.2) from the strip-theory trim of the same aircraft, and
    // the rigid-body model with the same section loads and the apparent mass, from its own
    // quasi-steady trim (flexwing::aircraft::rigid::classical_check).
    let a = aircraft(RIGID, true)?;
    let check = rigid::classical_check(
        &a.model,
        &SteadyFlight::from_model(&a.model),
        "elevator",
        "thrust",
    )?;
    let (rt, lon, cl) = (&check.strip_trim, &check.longitudinal, &check.consistent);
    let four = [
        lon.phugoid.omega_n,
        lon.phugoid.zeta,
        lon.short_period.omega_n,
        lon.short_period.zeta,
    ];
    cases.push(("4x4 rigid-aircraft model (theory §10.2)".into(), four));
    let consistent = [
        cl.phugoid.omega_n,
        cl.phugoid.zeta,
        cl.short_period.omega_n,
        cl.short_period.zeta,
    ];
    cases.push((
        "rigid-body model, same quasi-steady loads and apparent mass".into(),
        consistent,
    ));
    cases.push(("paper, present analysis".into(), PAPER_TABLE4));
    cases.push(("paper, Roskam (Ref. 18)".into(), ROSKAM_TABLE4));
    let names = [
        "Phugoid frequency [rad/s]",
        "Phugoid damping",
        "Short-period frequency [rad/s]",
        "Short-period damping",
    ];
    let mut header = vec!["case".to_string()];
    header.extend(names.iter().map(|s| s.to_string()));
    let rows: Vec<Vec<String>> = cases
        .iter()
        .map(|(l, v)| {
            let mut r = vec![l.clone()];
            r.extend(v.iter().map(|x| format!("{x:.4}")));
            r
        })
        .collect();
    let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
    table::write_csv_strings(&dir.join("table4.csv"), &hdr, &rows)?;
    let qs = cases[1].1;
    let diff: Vec<String> = (0..4).map(|k| pct(qs[k], consistent[k])).collect();
    let diff4: Vec<String> = (0..4).map(|k| pct(qs[k], four[k])).collect();
    // Sensitivities of the 4x4 to the data the paper omits (theory.md §10.2).
    let with_iyy = |iyy: f64| -> Result<f64> {
        let o = LongitudinalOptions::with_pitch_inertia(rt, iyy);
        Ok(rigid::longitudinal(&a.model, rt, &o)?.short_period.omega_n)
    };
    let iyy = lon.pitch_inertia;
    let dw_diyy = (with_iyy(iyy + 1.0)? - with_iyy(iyy - 1.0)?) / 2.0;
    writeln!(
        report,
        "## Table 4: rigid-aircraft flight dynamics at {speed} m/s\n\n\
         The complete aircraft (`models/patil-aircraft.toml`, stiffness x{RIGID:e}) trimmed and \
         linearised in free flight (theory.md §4.2, formulation A), the roots classified from \
         their eigenvectors, beside the classical 4x4 longitudinal model built from the \
         strip-theory trim of the same aircraft (`flexwing::aircraft::rigid`) and the paper.\n"
    )?;
    report.push_str(&table::markdown_table(&hdr, &rows));
    writeln!(
        report,
        "\nThe proof of the free-flight formulation: the free beam assembly with quasi-steady \
         airloads against the rigid-body model with the same section loads and apparent mass \
         (body axes about the c.g., no beam): phugoid {} % / {} %, short period {} % / {} % \
         (frequency / damping; the rest is the residual flexibility and shrinks with the \
         stiffness, test `free_flight_of_the_stiff_aircraft_is_the_rigid_aircraft`). Against the \
         classical 4x4 of theory §10.2 the differences are {} % / {} %, {} % / {} %: it leaves out \
         the apparent mass (2.3 kg in heave, 8.6 kg m^2 in pitch, mostly the tail's) and the \
         pitch-rate terms of the loads. With the Peters inflow (the paper's method) the lift \
         lags and the short period is {:.3} rad/s, ζ {:.3}.\n\n\
         The paper's numbers need aircraft data it does not give (theory §10.2): the pitch inertia \
         I_yy = {iyy:.1} kg m^2 here (payload 200 plus boom and tail); dω_sp/dI_yy = {dw_diyy:.5} \
         rad/s per kg m^2, so the paper's 5.47 rad/s needs I_yy ≈ {:.0} kg m^2; the phugoid is set \
         by the c.g. position and the tail arm (the boom mass is AeroBeams', not the paper's).\n",
        diff[0],
        diff[1],
        diff[2],
        diff[3],
        diff4[0],
        diff4[1],
        diff4[2],
        diff4[3],
        cases[0].1[2],
        cases[0].1[3],
        iyy + (PAPER_TABLE4[2] - four[2]) / dw_diyy,
    )?;
    for (l, v) in &cases {
        rows_json.push(json!({"case": l, "phugoid_rad_s": v[0], "phugoid_damping": v[1], "short_period_rad_s": v[2], "short_period_damping": v[3]}));
    }
    Ok(json!({"cases": rows_json, "pitch_inertia": iyy, "d_omega_sp_d_iyy": dw_diyy}))
}

/// Fig. 10: trim angle of attack against speed, flexible and rigid; Fig. 11: the deformed wing at
/// the 25 m/s trim.
pub(super) fn fig10_fig11(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let speeds = speeds(20.0, 35.0, 0.5);
    let flexible = aircraft(1.0, false)?;
    let rigid_ac = aircraft(RIGID, false)?;
    let f = flexible.sweep(&speeds);
    let r = rigid_ac.sweep(&speeds);
    let mut rows = Vec::new();
    for p in &f.points {
        let rr = r
            .points
            .iter()
            .find(|q| (q.speed_m_s - p.speed_m_s).abs() < 1e-9);
        rows.push(vec![
            p.speed_m_s,
            p.root_aoa_deg,
            rr.map_or(f64::NAN, |q| q.root_aoa_deg),
            p.elevator_deg.unwrap_or(f64::NAN),
            rr.and_then(|q| q.elevator_deg).unwrap_or(f64::NAN),
            p.thrust_n.unwrap_or(f64::NAN),
            p.tip_displacement.map_or(f64::NAN, |t| t[2]),
        ]);
    }
    table::write_csv(
        &dir.join("fig10_trim.csv"),
        &[
            "speed_m_s",
            "aoa_flexible_deg",
            "aoa_rigid_deg",
            "elevator_flexible_deg",
            "elevator_rigid_deg",
            "thrust_flexible_n",
            "tip_u3_flexible_m",
        ],
        &rows,
    )?;
    let curve = |s: &TrimSweep| {
        s.points
            .iter()
            .map(|p| (p.speed_m_s, p.root_aoa_deg))
            .collect()
    };
    let chart = Chart::new(
        "Fig. 10: trim angle of attack against speed",
        "speed [m/s]",
        "root angle of attack [deg]",
    )
    .with_series(Series::new("flexible", curve(&f), Style::LinePoints))
    .with_series(Series::new(
        format!("rigid (stiffness x{RIGID:e})"),
        curve(&r),
        Style::LinePoints,
    ));
    plot::draw_png_svg(dir, "fig10_trim_aoa", &chart)?;
    // Fig. 11: front view of the deformed wing, to scale.
    let t = flexible.trim_at(25.0)?;
    let sys = &flexible.flight.trim_system;
    let def = sys.deformed_nodes(&t.steady.x);
    let und = sys.node_positions();
    let mut front = Chart::new(
        "Fig. 11: wing at the 25 m/s trim (front view, to scale)",
        "x1 [m]",
        "x3 [m]",
    );
    front.equal_aspect = true;
    let mut fig11_rows = Vec::new();
    for name in ["left_wing", "right_wing"] {
        let mem = flexible.model.member_by_name(name).context("wing member")?;
        front.series.push(
            Series::new(
                format!("{name} undeformed"),
                mem.nodes.iter().map(|&j| (und[j][0], und[j][2])).collect(),
                Style::Dashed,
            )
            .colored(1),
        );
        front.series.push(
            Series::new(
                format!("{name} at trim"),
                mem.nodes.iter().map(|&j| (def[j][0], def[j][2])).collect(),
                Style::LinePoints,
            )
            .colored(0),
        );
        for &j in &mem.nodes {
            fig11_rows.push(vec![und[j][0], def[j][0], def[j][1], def[j][2]]);
        }
    }
    table::write_csv(
        &dir.join("fig11_wing.csv"),
        &["x1_undeformed", "x1", "x2", "x3"],
        &fig11_rows,
    )?;
    plot::draw_png_svg(dir, "fig11_wing_25", &front)?;
    let at = |s: &TrimSweep, u: f64| {
        s.points
            .iter()
            .find(|p| (p.speed_m_s - u).abs() < 1e-9)
            .map(|p| p.root_aoa_deg)
    };
    let mut text_rows = Vec::new();
    for u in [20.0, 25.0, 30.0, 35.0] {
        text_rows.push(vec![
            num(u),
            at(&f, u).map_or("-".into(), |v| format!("{v:.3}")),
            at(&r, u).map_or("-".into(), |v| format!("{v:.3}")),
        ]);
    }
    let p25 = flexible.flight.point(&flexible.model, &t);
    let tip = p25.tip_displacement.unwrap_or([f64::NAN; 3]);
    let right_tip = flexible
        .model
        .node_by_name("right_tip")
        .context("right_tip")?;
    let inboard = und[right_tip][0] - def[right_tip][0];
    writeln!(
        report,
        "## Fig. 10: trim angle of attack against speed; Fig. 11: the wing at the 25 m/s trim\n\n\
         Monolithic trim (structure, attitude, elevator, thrust by one Newton solve) of the free \
         aircraft from 20 to 35 m/s in 0.5 m/s steps, flexible and rigid (x{RIGID:e}). As in the \
         paper, the flexible aircraft needs more angle of attack than the rigid one, more so at \
         low speed: its bent wing tilts the lift inward.\n"
    )?;
    report.push_str(&table::markdown_table(
        &["speed [m/s]", "flexible [deg]", "rigid [deg]"],
        &text_rows,
    ));
    writeln!(
        report,
        "\nAt 25 m/s the flexible trim has the tip {:.2} m above the root ({:.2} m inboard); \
         failures: {} flexible, {} rigid.\n",
        tip[2],
        inboard,
        f.failures.len(),
        r.failures.len()
    )?;
    Ok(
        json!({"flexible": f.points, "rigid": r.points, "failures_flexible": f.failures, "failures_rigid": r.failures}),
    )
}

/// Fig. 13: flight-dynamics roots of the rigid, stiffened (x5) and flexible aircraft over speed.
pub(super) fn fig13(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let speeds = speeds(20.0, 35.0, 2.5);
    let kinds = [
        FlightModeKind::Phugoid,
        FlightModeKind::ShortPeriod,
        FlightModeKind::DutchRoll,
        FlightModeKind::Roll,
        FlightModeKind::Spiral,
    ];
    let mut chart = Chart::new(
        "Fig. 13: flight-dynamics roots, 20-35 m/s",
        "Re s [1/s]",
        "Im s [rad/s]",
    );
    let mut zoom = Chart::new("near the origin", "Re s [1/s]", "Im s [rad/s]");
    zoom.x_range = Some((-0.3, 0.15));
    zoom.y_range = Some((-0.05, 1.5));
    let mut rows = Vec::new();
    let mut table_rows = Vec::new();
    for (slot, (label, factor)) in [
        ("rigid", RIGID),
        ("stiffened x5", STIFFENED),
        ("flexible", 1.0),
    ]
    .into_iter()
    .enumerate()
    {
        let a = aircraft(factor, false)?;
        let sweep = a.sweep(&speeds);
        let mut pts = Vec::new();
        for (p, t) in sweep.points.iter().zip(&sweep.states) {
            let modes = a.flight.flight_modes(t, 60)?;
            for k in kinds {
                if let Some(m) = first_of(&modes, k) {
                    pts.push((m.eigenvalue.re, m.eigenvalue.im));
                    rows.push(vec![
                        factor,
                        p.speed_m_s,
                        kinds.iter().position(|&q| q == k).unwrap_or(0) as f64,
                        m.eigenvalue.re,
                        m.eigenvalue.im,
                    ]);
                    if (p.speed_m_s - 25.0).abs() < 1e-9 {
                        table_rows.push(vec![
                            label.to_string(),
                            k.name().to_string(),
                            format!("{:.4} {:+.4}i", m.eigenvalue.re, m.eigenvalue.im),
                            format!("{:.4}", m.frequency_rad_s),
                            format!("{:.4}", m.damping_ratio),
                        ]);
                    }
                }
            }
        }
        chart
            .series
            .push(Series::new(label, pts.clone(), Style::Points).colored(slot));
        zoom.series
            .push(Series::new(label, pts, Style::Points).colored(slot));
    }
    table::write_csv(
        &dir.join("fig13_roots.csv"),
        &[
            "stiffness_factor",
            "speed_m_s",
            "root (0 phugoid, 1 short period, 2 Dutch roll, 3 roll, 4 spiral)",
            "re",
            "im",
        ],
        &rows,
    )?;
    // Two images: the stacked layout shares one x range between its panels.
    zoom.title = "Fig. 13, magnified: the roots near the origin".into();
    plot::draw_png_svg(dir, "fig13_flight_roots", &chart)?;
    plot::draw_png_svg(dir, "fig13_flight_roots_origin", &zoom)?;
    writeln!(
        report,
        "## Fig. 13: flight-dynamics roots of the rigid, stiffened and flexible aircraft\n\n\
         Roots of the trimmed free aircraft at 20-35 m/s (2.5 m/s steps), classified from their \
         eigenvectors; the table gives 25 m/s. Phugoid and short period move with flexibility; \
         in the flexible aircraft the short period couples with wing bending and is no longer a \
         rigid-body root (it is listed as elastic when less than half of its motion is rigid).\n"
    )?;
    report.push_str(&table::markdown_table(
        &["aircraft", "root", "s [1/s]", "|s| [rad/s]", "damping"],
        &table_rows,
    ));
    report.push('\n');
    Ok(json!({"rows": rows.len()}))
}

/// The built-in wing with gravity at root angle `alpha` [deg], every stiffness times
/// `stiffness`: model, system with airloads, and the nonlinear studies' steady settings with the
/// stability check off (these studies look at the roots themselves).
fn gravity_wing(
    alpha: f64,
    stiffness: f64,
) -> Result<(Model, flexwing::system::System, SteadyParams)> {
    let mut d = gravity_wing_deck(alpha)?;
    d.set_stiffness_factor(stiffness);
    let model = d.to_model()?;
    let system = flexwing::system::System::with_options(&model, &d.system_options(true))?;
    let mut params = nonlinear_steady(&d);
    params.check_stability = false;
    Ok((model, system, params))
}

/// Fig. 12: total vertical lift over rigid lift against speed, the wing at a root angle of 5°
/// (with gravity), nonlinear and linear structure.
pub(super) fn fig12(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let alpha = 5.0;
    let (model, flexible, params) = gravity_wing(alpha, 1.0)?;
    let (_, rigid_wing, _) = gravity_wing(alpha, RIGID)?;
    let root = model.node_by_name("root").context("root")?;
    // Vertical airload = −(vertical root reaction) − (vertical weight): the wing's equilibrium.
    let weight3 = flexible.total_mass() * model.gravity[2];
    let airload = |s: &flexwing::system::System, x: &[f64]| {
        -s.node_state(x, root).reaction_force[2] - weight3
    };
    let mut rows = Vec::new();
    let mut previous: Option<Vec<f64>> = None;
    for u in speeds(10.0, 35.0, 1.0) {
        let inputs = flexible.operating_point().at_speed(u);
        let nl = match flexwing::static_solve::solve_at(
            &flexible,
            &inputs,
            &params,
            previous.as_deref(),
        ) {
            Ok(s) => s.x,
            Err(_) => continue,
        };
        previous = Some(nl.clone());
        let lin = flexwing::static_solve::linear_solve(&flexible, &inputs)?;
        let rig = flexwing::static_solve::solve_at(&rigid_wing, &inputs, &params, None)?.x;
        let l_rigid = airload(&rigid_wing, &rig);
        rows.push(vec![
            u,
            airload(&flexible, &nl) / l_rigid,
            airload(&flexible, &lin) / l_rigid,
            l_rigid,
        ]);
    }
    table::write_csv(
        &dir.join("fig12_lift_ratio.csv"),
        &[
            "speed_m_s",
            "nonlinear_ratio",
            "linear_ratio",
            "rigid_lift_n",
        ],
        &rows,
    )?;
    let chart = Chart::new(
        format!("Fig. 12: total lift / rigid lift, root angle {alpha} deg"),
        "speed [m/s]",
        "vertical lift / rigid lift",
    )
    .with_series(Series::new(
        "nonlinear",
        rows.iter().map(|r| (r[0], r[1])).collect(),
        Style::LinePoints,
    ))
    .with_series(Series::new(
        "linear",
        rows.iter().map(|r| (r[0], r[2])).collect(),
        Style::Dashed,
    ));
    plot::draw_png_svg(dir, "fig12_lift_ratio", &chart)?;
    let pick: Vec<Vec<String>> = rows
        .iter()
        .filter(|r| (r[0] % 5.0).abs() < 1e-9)
        .map(|r| vec![num(r[0]), format!("{:.4}", r[1]), format!("{:.4}", r[2])])
        .collect();
    writeln!(
        report,
        "## Fig. 12: total lift over rigid lift, wing at a root angle of {alpha} deg\n\n\
         The cantilever wing (`models/patil-wing.toml`, gravity on) at a root angle of attack of \
         {alpha} deg: the vertical airload (vertical root reaction minus weight) of the nonlinear \
         steady state and of the linear solution about the undeformed wing \
         (`static_solve::linear_solve`), over that of the rigid wing (stiffness x{RIGID:e}). The \
         linear analysis keeps the lift vertical and gains lift from the wash-in; the nonlinear \
         one loses it as the bent wing tilts its lift inward.\n"
    )?;
    report.push_str(&table::markdown_table(
        &["speed [m/s]", "nonlinear", "linear"],
        &pick,
    ));
    report.push('\n');
    Ok(json!({"rows": rows}))
}

/// Fig. 14: the complete aircraft's aeroelastic roots against the cantilever wing's, linear
/// (about the undeformed wing) and nonlinear (about the steady state at the aircraft's trim
/// angle), over speed; the complete aircraft's first oscillatory instability.
pub(super) fn fig14(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let speeds = speeds(20.0, 50.0, 2.0);
    let a = aircraft(1.0, false)?;
    let sweep = a.sweep(&speeds);
    let mut full_pts = Vec::new();
    let mut lin_pts = Vec::new();
    let mut nl_pts = Vec::new();
    let mut rows = Vec::new();
    // Least-damped oscillatory non-neutral root of the aircraft at each speed.
    let mut least: Vec<(f64, f64, f64)> = Vec::new();
    for (p, t) in sweep.points.iter().zip(&sweep.states) {
        let modes = a.flight.flight_modes(t, 60)?;
        let osc: Vec<&FlightMode> = modes
            .iter()
            .filter(|m| {
                m.eigenvalue.im > 1e-6
                    && m.eigenvalue.im < 45.0
                    && !matches!(m.name, FlightModeKind::Neutral | FlightModeKind::Aero)
                    && m.name != FlightModeKind::Phugoid
            })
            .collect();
        for m in &osc {
            full_pts.push((m.eigenvalue.re, m.eigenvalue.im));
            rows.push(vec![0.0, p.speed_m_s, m.eigenvalue.re, m.eigenvalue.im]);
        }
        if let Some(m) = osc
            .iter()
            .filter(|m| m.name == FlightModeKind::Elastic)
            .max_by(|x, y| x.eigenvalue.re.total_cmp(&y.eigenvalue.re))
        {
            least.push((p.speed_m_s, m.eigenvalue.re, m.eigenvalue.im));
        }
        // The cantilever wing at the trim angle, nonlinear and linear.
        let (_, sys, params) = gravity_wing(p.root_aoa_deg, 1.0)?;
        let inputs = sys.operating_point().at_speed(p.speed_m_s);
        let x_lin = sys.initial_state_at(&inputs);
        if let Ok(ms) = flexwing::modes::modes_at(&sys, &inputs, &x_lin, 5) {
            for md in ms {
                lin_pts.push((md.eigenvalue.re, md.eigenvalue.im));
                rows.push(vec![1.0, p.speed_m_s, md.eigenvalue.re, md.eigenvalue.im]);
            }
        }
        if let Ok(st) = flexwing::static_solve::solve_at(&sys, &inputs, &params, None) {
            if let Ok(ms) = flexwing::modes::modes_at(&sys, &inputs, &st.x, 5) {
                for md in ms {
                    nl_pts.push((md.eigenvalue.re, md.eigenvalue.im));
                    rows.push(vec![2.0, p.speed_m_s, md.eigenvalue.re, md.eigenvalue.im]);
                }
            }
        }
    }
    table::write_csv(
        &dir.join("fig14_roots.csv"),
        &[
            "analysis (0 complete aircraft, 1 linear wing, 2 nonlinear wing at trim angle)",
            "speed_m_s",
            "re",
            "im",
        ],
        &rows,
    )?;
    let mut chart = Chart::new(
        "Fig. 14: aeroelastic roots, 20-50 m/s",
        "Re s [1/s]",
        "Im s [rad/s]",
    );
    chart
        .series
        .push(Series::new("complete aircraft", full_pts.clone(), Style::Points).colored(0));
    chart
        .series
        .push(Series::new("linear wing", lin_pts.clone(), Style::Points).colored(1));
    chart.series.push(
        Series::new(
            "nonlinear wing at the trim angle",
            nl_pts.clone(),
            Style::Points,
        )
        .colored(2),
    );
    let mut zoom = chart.clone();
    zoom.title = "Fig. 14, magnified: near the imaginary axis".into();
    zoom.x_range = Some((-1.5, 0.5));
    plot::draw_png_svg(dir, "fig14_aeroelastic_roots", &chart)?;
    plot::draw_png_svg(dir, "fig14_aeroelastic_roots_near_axis", &zoom)?;
    // First crossing of the least-damped elastic root, bracketed on the grid and bisected to
    // 0.01 m/s (a trim and an eigen solve per step), following the root nearest in frequency.
    let least_at = |u: f64, near: f64| -> Option<(f64, f64)> {
        let t = a.trim_at(u).ok()?;
        let modes = a.flight.flight_modes(&t, 60).ok()?;
        modes
            .iter()
            .filter(|m| m.name == FlightModeKind::Elastic && m.eigenvalue.im > 1e-6)
            .min_by(|x, y| {
                (x.eigenvalue.im - near)
                    .abs()
                    .total_cmp(&(y.eigenvalue.im - near).abs())
            })
            .map(|m| (m.eigenvalue.re, m.eigenvalue.im))
    };
    let crossing = least
        .windows(2)
        .find(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .and_then(|w| {
            let (mut lo, mut hi, mut freq) = (w[0].0, w[1].0, w[1].2);
            while hi - lo > 0.01 {
                let mid = 0.5 * (lo + hi);
                let (re, im) = least_at(mid, freq)?;
                freq = im;
                if re < 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Some((0.5 * (lo + hi), freq))
        });
    let text = match crossing {
        Some((u, w)) => format!(
            "The complete aircraft flutters at {u:.2} m/s, {w:.2} rad/s (least-damped elastic root \
             crossing, bisected to 0.01 m/s)."
        ),
        None => format!(
            "No elastic root of the complete aircraft crosses into the right half-plane between 20 \
             and 50 m/s (least damped at 50 m/s: Re s = {:.3} 1/s).",
            least.last().map_or(f64::NAN, |l| l.1)
        ),
    };
    writeln!(
        report,
        "## Fig. 14: aeroelastic roots of the complete aircraft against the cantilever wing\n\n\
         The trimmed free aircraft (flexible) from 20 to 50 m/s in 2 m/s steps, against the \
         cantilever wing (gravity on) linearised about the undeformed wing and about its \
         nonlinear steady state at the aircraft's trim angle of attack at each speed. \
         {text} Trim failures: {}.\n",
        sweep.failures.len()
    )?;
    Ok(
        json!({"flutter": crossing.map(|(u, w)| json!({"speed_m_s": u, "frequency_rad_s": w})), "failures": sweep.failures}),
    )
}
