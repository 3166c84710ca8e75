//! `flexwing reproduce`: every study of Patil, Hodges & Cesnik (2001) implemented so far, on the
//! built-in HALE wing, written beside the paper's numbers.

mod aircraft;
mod angle_of_attack;
mod dynamics;
mod html;
mod linear;
mod pazy;
mod stall_loops;
mod structure;
mod tip_load;

use angle_of_attack::{fig2, fig7};
use linear::table3;
use structure::{fig4, table2};
use tip_load::{fig6, tip_load_flutter};

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use flexwing::deck;
use flexwing::model::Model;
use flexwing::study::{self, interpolate, zero_crossings, CantileverFrequencies, FlutterOnset};
use flexwing::system::SystemOptions;
use nalgebra::Vector3;
use serde_json::json;

use crate::commands::out_dir;
use crate::flutter_cmd::{crossing_table, result_json, run_sweep, write_vg, VgExtras, VgReference};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::ReproduceArgs;
use flexwing::flutter;

/// Paper Table 2, "Present analysis" (8 elements) [rad/s].
const PAPER_TABLE2: [f64; 5] = [2.247, 14.606, 44.012, 31.146, 31.739];
/// Paper Table 2, "Exact" [rad/s].
const PAPER_EXACT: [f64; 5] = [2.243, 14.056, 39.356, 31.046, 31.718];
const MODE_NAMES: [&str; 5] = [
    "First flatwise bending",
    "Second flatwise bending",
    "Third flatwise bending",
    "First torsion",
    "First edgewise bending",
];

/// The built-in wing deck, to edit in code before [`deck::Deck::to_model`] checks and meshes it.
fn builtin_wing() -> Result<deck::Deck> {
    Ok(deck::read_str(
        deck::PATIL_WING,
        deck::PATIL_WING_NAME,
        &[],
    )?)
}

/// The member `wing` of the built-in deck.
fn wing_member(d: &mut deck::Deck) -> &mut deck::MemberInput {
    d.member_mut("wing")
        .expect("the built-in deck has a member called wing")
}

fn wing(elements: usize) -> Result<Model> {
    let mut d = builtin_wing()?;
    wing_member(&mut d).elements = elements;
    Ok(d.to_model()?)
}

/// Exact frequencies from the model's own section data (uniform straight cantilever).
fn exact_of(m: &Model) -> CantileverFrequencies {
    let s = &m.elements[0].section;
    let length: f64 = m.elements.iter().map(|e| e.length).sum();
    let i11 = s.mass[(3, 3)];
    CantileverFrequencies::exact(
        length,
        1.0 / s.compliance[(4, 4)],
        1.0 / s.compliance[(5, 5)],
        1.0 / s.compliance[(3, 3)],
        s.mass[(0, 0)],
        i11,
    )
}

fn pct(a: f64, b: f64) -> String {
    format!("{:+.2}", 100.0 * (a - b) / b)
}

/// Where each study ended: the length of the report and the number of files written.
#[derive(Default)]
struct Marks(Vec<(usize, usize)>);

impl Marks {
    fn record(&mut self, report: &str) {
        self.0.push((report.len(), table::written_files().len()));
    }

    /// Each study's text with the SVG figures it drew (their text, read back from the staged
    /// output), the report's title with nothing.
    fn chunks(&self, report: &str) -> Vec<html::Chunk> {
        let files = table::written_files();
        let (mut text_from, mut files_from) = (0, 0);
        let mut chunks = Vec::new();
        for &(text_to, files_to) in &self.0 {
            let figures = files[files_from..files_to]
                .iter()
                .filter(|p| p.extension().is_some_and(|e| e == "svg"))
                .filter_map(|p| {
                    let name = p.file_name()?.to_string_lossy().into_owned();
                    Some((name, table::read_output(p)?))
                })
                .collect();
            chunks.push(html::Chunk {
                markdown: report[text_from..text_to].to_owned(),
                figures,
            });
            (text_from, files_from) = (text_to, files_to);
        }
        chunks
    }
}

pub fn run(args: &ReproduceArgs) -> Result<()> {
    let dir = out_dir(&args.out, "reproduce")?;
    let mut report = String::from("# flexwing: reproduction of Patil, Hodges & Cesnik (2001)\n\n");
    let wing = args.study.as_deref().is_none_or(|s| s == "wing");
    let plane = args.study.as_deref().is_none_or(|s| s == "aircraft");
    let mut out = serde_json::Map::new();
    // After each study: how far the report and the written files had got (REPORT.html puts
    // the figures a study drew beside the text it wrote).
    let mut marks = Marks::default();
    if wing {
        out.insert("table2".into(), table2(&dir, &mut report)?);
        marks.record(&report);
        out.insert("fig4".into(), fig4(&dir, &mut report)?);
        marks.record(&report);
        out.insert("table3".into(), table3(&dir, &mut report)?);
        marks.record(&report);
        out.insert("fig7".into(), fig7(&dir, &mut report)?);
        marks.record(&report);
        let (f2, tip_curves) = fig2(&dir, &mut report)?;
        marks.record(&report);
        out.insert("fig2".into(), f2);
        let (f8, upward, downward) = tip_load_flutter(&dir, &mut report)?;
        marks.record(&report);
        out.insert("fig8_fig9".into(), f8);
        out.insert(
            "fig6".into(),
            fig6(&dir, &mut report, &tip_curves, &upward, &downward)?,
        );
        marks.record(&report);
    }
    if args.study.as_deref().is_none_or(|s| s == "dynamics") {
        out.insert("dynamics_lco".into(), dynamics::lco(&dir, &mut report)?);
        marks.record(&report);
        out.insert("dynamics_gust".into(), dynamics::gust(&dir, &mut report)?);
        marks.record(&report);
        out.insert(
            "dynamics_stall_loops".into(),
            stall_loops::loops(&dir, &mut report)?,
        );
        marks.record(&report);
    }
    if args.study.as_deref() == Some("pazy") {
        report = String::from("# flexwing: the Pazy wing (AePW3)\n\n");
        out.insert("pazy".into(), pazy::run(&dir, &mut report, &mut marks)?);
    }
    if plane {
        out.insert("table4".into(), aircraft::table4(&dir, &mut report)?);
        marks.record(&report);
        out.insert(
            "fig10_fig11".into(),
            aircraft::fig10_fig11(&dir, &mut report)?,
        );
        marks.record(&report);
        out.insert("fig12".into(), aircraft::fig12(&dir, &mut report)?);
        marks.record(&report);
        out.insert("fig13".into(), aircraft::fig13(&dir, &mut report)?);
        marks.record(&report);
        out.insert("fig14".into(), aircraft::fig14(&dir, &mut report)?);
        marks.record(&report);
    }
    table::write_text(&dir.join("REPORT.md"), &report)?;
    let page = html::render("flexwing: reproduce", &marks.chunks(&report));
    table::write_text(&dir.join("REPORT.html"), &page)?;
    table::commit_outputs()?;
    if args.json {
        out.insert("output_folder".into(), json!(dir.display().to_string()));
        let out = serde_json::Value::Object(out);
        crate::commands::emit(&format!("{}\n", serde_json::to_string_pretty(&out)?))?;
    } else {
        crate::commands::emit(&format!("{report}wrote {}\n", dir.display()))?;
    }
    Ok(())
}

fn speeds(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|i| from + step * i as f64).collect()
}

/// The built-in wing with gravity at a root angle of attack `alpha` [deg].
fn gravity_wing_deck(alpha: f64) -> Result<deck::Deck> {
    let mut d = builtin_wing()?;
    d.set_root_aoa_deg(alpha);
    d.set_gravity(true);
    Ok(d)
}

/// The deck's steady-state settings with at least 10 load steps, as the nonlinear studies
/// solve their first steady state.
fn nonlinear_steady(d: &deck::Deck) -> flexwing::static_solve::SteadyParams {
    let mut steady = d.steady_params();
    steady.load_steps = steady.load_steps.max(10);
    steady
}

/// The built-in wing at root angle of attack `alpha` [deg] with gravity, and a nonlinear
/// stability sweep over `speeds` tracking 5 modes (10 load steps for the first steady state).
fn nonlinear_case(
    alpha: f64,
    speeds: Vec<f64>,
) -> Result<(flexwing::Model, flutter::StabilityParams)> {
    let d = gravity_wing_deck(alpha)?;
    let steady = nonlinear_steady(&d);
    let params = flutter::StabilityParams {
        speeds,
        modes: 5,
        linear: false,
        steady,
        ..Default::default()
    };
    Ok((d.to_model()?, params))
}

/// The boundary-curve settings of a study from the sweep it would run at one parameter value
/// (its speeds are the seeding sweeps' and the speed window).
fn boundary_params(
    range: (f64, f64),
    sweep: &flutter::StabilityParams,
) -> flexwing::flutter_boundary::CurveParams {
    flexwing::flutter_boundary::CurveParams {
        range,
        sweep: sweep.clone(),
        point: flexwing::flutter_point::PointParams {
            linear: sweep.linear,
            steady: flexwing::static_solve::SteadyParams {
                check_stability: false,
                ..sweep.steady
            },
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Append the problems of a study to the report (nothing if there were none).
fn report_problems(report: &mut String, problems: &[String]) {
    if !problems.is_empty() {
        let _ = writeln!(report, "Problems:\n");
        for p in problems {
            let _ = writeln!(report, "- {p}");
        }
        report.push('\n');
    }
}

/// Static tip displacement (last element's centre) against speed at the root angles of attack
/// of the paper's Fig. 6: (root AoA [deg], (speed, u3) points).
type TipCurves = Vec<(f64, Vec<(f64, f64)>)>;
