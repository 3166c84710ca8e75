//! `reproduce --study pazy`: the Pazy wing of the AePW3 working group (models/pazy-wing.toml,
//! docs/pazy.md) beside the data of the public repository UM-A2SRL/AePW3-LDWG (commit 396710a,
//! re-tabulated in shared/data/pazy/; "AP" below): modes, static tip-mass sweeps, static
//! aeroelastic sweeps, undeformed flutter and the hump-flutter onset and offset against the
//! root angle of attack.

use super::*;

use flexwing::deck::{LumpedInertia, LumpedMassInput, SmearSetting};
use flexwing::jobs::{self, FlutterRequest, ModesRequest};

/// Semispan of the beam model [m] (AP pazy_beam_nodes.csv, node 16).
const SEMISPAN: f64 = 0.549843728;

/// UM/NAST beam modes [Hz], undeformed: OOP1, OOP2, T1, OOP3, IP1 (AP
/// 03_2023_JA_Riso_Cesnik/01_Modal_Undeformed/00_Comparisons, pazy_modal_frequencies.csv).
const UM_NAST_SKIN1: [f64; 5] = [
    4.190633791,
    28.49324108,
    41.8789275,
    83.06458617,
    105.8919038,
];
const UM_NAST_SKIN0: [f64; 5] = [
    4.22224611,
    28.38901543,
    41.4655229,
    82.52158594,
    108.6508068,
];
/// GVT, skin1 (same file): OOP1, OOP2, T1, OOP3 (GVT mode 5), IP1 (GVT mode 4).
const GVT_SKIN1: [f64; 5] = [4.26, 28.5, 42.0, 81.5, 60.7];
const MODE_NAMES: [&str; 5] = ["OOP1", "OOP2", "T1", "OOP3", "IP1"];

/// Static tip-mass sweeps, skin1 (AP, pazy_static_tipmass_sweep.csv): the experiment (Avin et
/// al. 2022) as (mass [kg], tip uz [% semispan]) for the bending case and (mass, uz, twist
/// [deg]) for the torsion case, and UM/NAST's beam at 0.5 kg steps.
const BENDING_EXPERIMENT: [(f64, f64); 16] = [
    (0.0, 0.0),
    (0.2, -4.251874756),
    (0.4, -8.421604959),
    (0.6, -12.48736623),
    (0.8, -16.4541903),
    (1.0, -21.15152495),
    (1.2, -24.46579997),
    (1.4, -28.48518443),
    (1.6, -31.83480283),
    (1.8, -34.90300793),
    (2.0, -37.733691),
    (2.2, -40.39402264),
    (2.4, -43.58650549),
    (2.6, -45.89576768),
    (2.8, -48.06856686),
    (3.0, -50.08695853),
];
const BENDING_UM_NAST: [(f64, f64); 7] = [
    (0.0, 0.0),
    (0.5, -10.43485597),
    (1.0, -20.00950265),
    (1.5, -28.36847326),
    (2.0, -35.44408434),
    (2.5, -41.3442714),
    (3.0, -46.24436169),
];
const TORSION_EXPERIMENT: [(f64, f64, f64); 14] = [
    (0.0, 0.0, 0.0),
    (0.2, -4.814640716, 1.04349621),
    (0.4, -9.505549305, 2.058492214),
    (0.6, -13.97421293, 2.995112649),
    (0.8, -18.32987475, 3.945983187),
    (1.0, -22.16478255, 4.835643054),
    (1.2, -26.01405806, 5.605796371),
    (1.4, -29.40532466, 6.268750047),
    (1.8, -35.58689922, 7.4032526),
    (2.0, -38.20867445, 8.005643336),
    (2.2, -40.71484107, 8.410151953),
    (2.4, -43.07035883, 8.765756807),
    (2.6, -45.1028151, 9.023877999),
    (2.8, -47.00153641, 9.218521457),
];
const TORSION_UM_NAST: [(f64, f64, f64); 7] = [
    (0.0, 0.0, 0.0),
    (0.5, -10.44216902, 2.847866671),
    (1.0, -19.92410837, 5.389195857),
    (1.5, -28.07714054, 7.498451765),
    (2.0, -34.87370268, 9.170990395),
    (2.5, -40.46944853, 10.46584297),
    (3.0, -45.07312671, 11.45861399),
];

/// Undeformed flutter, no tip mass (AP 05_Flutter_Undeformed, pazy_flutter_undeformed.csv):
/// UM/NAST strip without tip loss and SOL145 Theodorsen strip: flutter [m/s], [Hz], divergence.
const UNDEFORMED_UM_NAST: [f64; 3] = [83.6014, 17.7247, 83.6168];
const UNDEFORMED_SOL145: [f64; 3] = [82.9041, 18.1703, 85.4947];

/// Hump flutter against the root angle of attack 3..7 deg (AP, pazy_flutter_deformed_vs_aoa.csv):
/// UM/NAST JFS-2023 (spanwise coefficients, follower) onset and offset, UM/NAST JA-2023 (strip
/// and tip loss) onset and offset [m/s].
const HUMP_AOA: [f64; 5] = [3.0, 4.0, 5.0, 6.0, 7.0];
const HUMP_JFS: [(f64, f64); 5] = [
    (50.584, 55.3466),
    (46.3701, 50.4475),
    (43.1374, 46.6971),
    (40.5816, 43.6758),
    (38.4865, 41.1943),
];
const HUMP_JA: [(f64, f64); 5] = [
    (48.23832531, 56.37473456),
    (44.39112773, 51.19642791),
    (41.44431788, 47.23235166),
    (39.11381388, 44.11012465),
    (37.18643295, 41.47912374),
];
/// The experiment (Drachinsky & Raveh 2022), up-sweep onset [m/s] and frequency [Hz] at 3, 5, 7.
const HUMP_EXPERIMENT: [(f64, f64, f64); 3] =
    [(3.0, 49.0, 30.0), (5.0, 43.0, 29.9), (7.0, 38.0, 29.4)];

fn pazy_deck(skin: bool) -> Result<deck::Deck> {
    let (text, name) = if skin {
        (deck::PAZY_WING, deck::PAZY_WING_NAME)
    } else {
        (deck::PAZY_WING_NOSKIN, deck::PAZY_WING_NOSKIN_NAME)
    };
    Ok(deck::read_str(text, name, &[])?)
}

fn with_spanwise(mut d: deck::Deck) -> deck::Deck {
    if let Some(t) = d
        .member_mut("wing")
        .and_then(|m| m.aero.as_mut())
        .and_then(|a| a.spanwise.as_mut())
    {
        t.enabled = true;
    }
    d
}

pub(super) fn run(dir: &Path, report: &mut String, marks: &mut Marks) -> Result<serde_json::Value> {
    let modes = modes_table(dir, report)?;
    marks.record(report);
    let tip = tip_mass(dir, report)?;
    marks.record(report);
    let static_aero = static_aero(dir, report)?;
    marks.record(report);
    let undeformed = undeformed_flutter(dir, report)?;
    marks.record(report);
    let hump = hump(dir, report)?;
    marks.record(report);
    Ok(
        json!({"modes": modes, "tip_mass": tip, "static_aero": static_aero,
              "undeformed_flutter": undeformed, "hump": hump}),
    )
}

fn modes_table(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let mut freqs = Vec::new();
    for skin in [true, false] {
        let loaded = jobs::load(pazy_deck(skin)?, false, false)?;
        let run = jobs::modes_analysis(
            &loaded,
            ModesRequest {
                count: 5,
                deformed: false,
            },
        )?;
        let f: Vec<f64> = run
            .modes
            .iter()
            .map(|m| m.frequency / (2.0 * std::f64::consts::PI))
            .collect();
        freqs.push(f);
    }
    let rows: Vec<Vec<String>> = (0..5)
        .map(|k| {
            vec![
                MODE_NAMES[k].to_string(),
                format!("{:.4}", freqs[0][k]),
                format!("{:.4}", UM_NAST_SKIN1[k]),
                pct(freqs[0][k], UM_NAST_SKIN1[k]),
                format!("{:.2}", GVT_SKIN1[k]),
                pct(freqs[0][k], GVT_SKIN1[k]),
                format!("{:.4}", freqs[1][k]),
                format!("{:.4}", UM_NAST_SKIN0[k]),
                pct(freqs[1][k], UM_NAST_SKIN0[k]),
            ]
        })
        .collect();
    let header = [
        "mode",
        "skin1 flexwing [Hz]",
        "UM/NAST",
        "%",
        "GVT",
        "%",
        "skin0 flexwing [Hz]",
        "UM/NAST",
        "%",
    ];
    let _ = writeln!(
        report,
        "## Modes of the undeformed wing, no gravity\n\nmodels/pazy-wing.toml (skin1) and \
         models/pazy-wing-noskin.toml (skin0) against the UM/NAST beam model of the same data and \
         the GVT (skin1; the GVT's IP1 is the wing on its stand).\n"
    );
    report.push_str(&table::markdown_table(&header, &rows));
    report.push('\n');
    table::write_csv_strings(&dir.join("pazy_modes.csv"), &header, &rows)?;
    Ok(
        json!({"skin1": freqs[0], "skin0": freqs[1], "um_nast_skin1": UM_NAST_SKIN1,
              "um_nast_skin0": UM_NAST_SKIN0, "gvt_skin1": GVT_SKIN1}),
    )
}

/// Tip uz [% semispan] and twist [deg, nose up] at `p16` of a static solution.
fn tip_of(out: &jobs::StaticRun) -> Result<(f64, f64)> {
    let p = out
        .output
        .report
        .points
        .iter()
        .find(|p| p.point == "p16")
        .context("the Pazy deck has a point p16")?;
    let phi = Vector3::from(p.rotation_vector);
    let r = nalgebra::Rotation3::new(phi);
    let b2 = r * Vector3::new(0.0, 1.0, 0.0);
    Ok((
        100.0 * p.displacement[2] / SEMISPAN,
        b2.z.atan2(b2.y).to_degrees(),
    ))
}

/// Static tip-mass sweeps with gravity, the self-weight deflection subtracted (as the data).
fn tip_mass(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    // Offsets from the 44 % axis of the 0.1 m chord (docs/pazy.md): mid-chord 0.006 m aft,
    // 0.04 m behind the trailing edge 0.096 m aft.
    let cases = [("bending", -0.006), ("torsion", -0.096)];
    let masses: Vec<f64> = (0..=6).map(|i| 0.5 * i as f64).collect();
    let mut out = serde_json::Map::new();
    let mut charts = Vec::new();
    let mut rows = Vec::new();
    for (case, offset) in cases {
        let mut points = Vec::new();
        let mut zero = (0.0, 0.0);
        for &m in &masses {
            let mut d = pazy_deck(true)?;
            d.set_gravity(true);
            d.solver.load_steps = 20;
            if m > 0.0 {
                d.lumped_masses.push(LumpedMassInput {
                    point: "p16".into(),
                    mass: m,
                    offset: [0.0, offset, 0.0],
                    inertia: Some(LumpedInertia::Diagonal([1e-6, 1e-6, 1e-6])),
                    smear: SmearSetting::Shared,
                });
            }
            let loaded = jobs::load(d, false, false)?;
            let run = jobs::static_analysis(&loaded)?;
            let (uz, twist) = tip_of(&run)?;
            if m == 0.0 {
                zero = (uz, twist);
            }
            points.push((m, uz - zero.0, twist - zero.1));
        }
        for &(m, uz, tw) in &points {
            let reference = if case == "bending" {
                BENDING_UM_NAST
                    .iter()
                    .find(|r| r.0 == m)
                    .map(|r| (r.1, f64::NAN))
            } else {
                TORSION_UM_NAST
                    .iter()
                    .find(|r| r.0 == m)
                    .map(|r| (r.1, r.2))
            };
            let (ruz, rtw) = reference.unwrap_or((f64::NAN, f64::NAN));
            rows.push(vec![
                case.to_string(),
                format!("{m:.1}"),
                format!("{uz:.2}"),
                format!("{ruz:.2}"),
                format!("{tw:.2}"),
                format!("{rtw:.2}"),
            ]);
        }
        let experiment: Vec<(f64, f64)> = if case == "bending" {
            BENDING_EXPERIMENT.to_vec()
        } else {
            TORSION_EXPERIMENT.iter().map(|r| (r.0, r.1)).collect()
        };
        let um: Vec<(f64, f64)> = if case == "bending" {
            BENDING_UM_NAST.to_vec()
        } else {
            TORSION_UM_NAST.iter().map(|r| (r.0, r.1)).collect()
        };
        let mut chart = Chart::new(
            format!("Pazy {case} tip-mass sweep (skin1, gravity, self-weight subtracted)"),
            "tip mass [kg]",
            "tip uz [% semispan]",
        )
        .with_series(Series::new(
            "flexwing",
            points.iter().map(|p| (p.0, p.1)).collect(),
            Style::LinePoints,
        ))
        .with_series(Series::new("UM/NAST beam", um, Style::Dashed))
        .with_series(Series::new("experiment", experiment, Style::Points));
        if case == "torsion" {
            chart = chart.with_series(Series::new(
                "flexwing twist [deg]",
                points.iter().map(|p| (p.0, p.2)).collect(),
                Style::LinePoints,
            ));
            chart = chart.with_series(Series::new(
                "UM/NAST twist [deg]",
                TORSION_UM_NAST.iter().map(|r| (r.0, r.2)).collect(),
                Style::Dashed,
            ));
            chart = chart.with_series(Series::new(
                "experiment twist [deg]",
                TORSION_EXPERIMENT.iter().map(|r| (r.0, r.2)).collect(),
                Style::Points,
            ));
        }
        charts.push(chart);
        out.insert(case.into(), json!(points));
    }
    let header = [
        "case",
        "mass [kg]",
        "flexwing uz [% semispan]",
        "UM/NAST uz",
        "flexwing twist [deg]",
        "UM/NAST twist",
    ];
    let _ = writeln!(
        report,
        "## Static tip-mass sweeps (skin1, gravity)\n\nA mass at the tip mid-chord (bending) or \
         0.04 m behind the tip trailing edge (torsion), the deflection of the wing under its own \
         weight subtracted (as in the data). Experiment: pazy_tipmass.png.\n"
    );
    report.push_str(&table::markdown_table(&header, &rows));
    report.push('\n');
    table::write_csv_strings(&dir.join("pazy_tipmass.csv"), &header, &rows)?;
    plot::draw_stacked_png_svg(
        dir,
        "pazy_tipmass",
        "Pazy wing: static tip-mass sweeps",
        &charts,
    )?;
    Ok(serde_json::Value::Object(out))
}

fn undeformed_flutter(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let run = jobs::flutter_analysis(
        pazy_deck(true)?,
        &FlutterRequest {
            speeds: jobs::speed_grid(40.0, 100.0, 2.0)?,
            linear: true,
            ..FlutterRequest::default()
        },
        &mut |_, _| {},
    )?;
    let find = |kind: flutter::InstabilityKind| {
        run.result
            .crossings
            .iter()
            .find(|c| c.kind == kind && c.onset)
            .cloned()
    };
    let f = find(flutter::InstabilityKind::Flutter).context("Pazy: no undeformed flutter")?;
    let d = find(flutter::InstabilityKind::Divergence).context("Pazy: no divergence")?;
    let ours = [f.speed, f.frequency / (2.0 * std::f64::consts::PI), d.speed];
    let names = [
        "flutter speed [m/s]",
        "flutter frequency [Hz]",
        "divergence [m/s]",
    ];
    let rows: Vec<Vec<String>> = (0..3)
        .map(|k| {
            vec![
                names[k].to_string(),
                format!("{:.2}", ours[k]),
                format!("{:.2}", UNDEFORMED_UM_NAST[k]),
                pct(ours[k], UNDEFORMED_UM_NAST[k]),
                format!("{:.2}", UNDEFORMED_SOL145[k]),
            ]
        })
        .collect();
    let header = [
        "",
        "flexwing",
        "UM/NAST strip, no tip loss",
        "%",
        "SOL145 Theodorsen strip",
    ];
    let _ = writeln!(
        report,
        "## Flutter of the undeformed wing (linear, no tip mass, no gravity, 2π strip theory)\n"
    );
    report.push_str(&table::markdown_table(&header, &rows));
    report.push('\n');
    table::write_csv_strings(&dir.join("pazy_flutter_undeformed.csv"), &header, &rows)?;
    write_vg(
        dir,
        "pazy_vg_undeformed",
        "Pazy wing: linear V-g about the undeformed wing",
        &run.result,
        &VgExtras::default(),
    )?;
    Ok(json!({"flexwing": ours, "um_nast": UNDEFORMED_UM_NAST, "sol145": UNDEFORMED_SOL145}))
}

fn hump(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let mut rows = Vec::new();
    let mut onsets = Vec::new();
    let mut offsets = Vec::new();
    let mut out = Vec::new();
    for (k, &alpha) in HUMP_AOA.iter().enumerate() {
        let run = jobs::flutter_analysis(
            with_spanwise(pazy_deck(true)?),
            &FlutterRequest {
                speeds: jobs::speed_grid(30.0, 64.0, 2.0)?,
                root_aoa_deg: Some(alpha),
                ..FlutterRequest::default()
            },
            &mut |_, _| {},
        )?;
        let flutter_crossings: Vec<&flutter::Crossing> = run
            .result
            .crossings
            .iter()
            .filter(|c| c.kind == flutter::InstabilityKind::Flutter)
            .collect();
        let onset = flutter_crossings.iter().find(|c| c.onset);
        let offset = onset.and_then(|o| {
            flutter_crossings
                .iter()
                .find(|c| !c.onset && c.speed > o.speed && c.mode == o.mode)
        });
        let on = onset.map_or(f64::NAN, |c| c.speed);
        let off = offset.map_or(f64::NAN, |c| c.speed);
        let hz = onset.map_or(f64::NAN, |c| c.frequency / (2.0 * std::f64::consts::PI));
        let experiment = HUMP_EXPERIMENT.iter().find(|e| e.0 == alpha);
        rows.push(vec![
            format!("{alpha:.0}"),
            format!("{on:.2}"),
            format!("{off:.2}"),
            format!("{hz:.2}"),
            experiment.map_or("-".into(), |e| format!("{:.0} ({:.1} Hz)", e.1, e.2)),
            experiment.map_or("-".into(), |e| pct(on, e.1)),
            format!("{:.2} / {:.2}", HUMP_JFS[k].0, HUMP_JFS[k].1),
            pct(on, HUMP_JFS[k].0),
            format!("{:.2} / {:.2}", HUMP_JA[k].0, HUMP_JA[k].1),
        ]);
        onsets.push((alpha, on));
        offsets.push((alpha, off));
        out.push(json!({"root_aoa_deg": alpha, "onset": on, "offset": off, "frequency_hz": hz}));
    }
    let header = [
        "root AoA [deg]",
        "flexwing onset [m/s]",
        "offset",
        "at [Hz]",
        "experiment onset",
        "% vs exp.",
        "UM/NAST JFS onset / offset",
        "% vs JFS",
        "UM/NAST JA-2023 onset / offset",
    ];
    let _ = writeln!(
        report,
        "## Hump flutter against the root angle of attack (skin1, no gravity, JFS-2023 spanwise \
         coefficients)\n\nNonlinear steady state under the airloads at each speed, then its \
         stability. The experiment is Drachinsky & Raveh (2022), up-sweep onset. Figure: \
         pazy_hump.png.\n"
    );
    report.push_str(&table::markdown_table(&header, &rows));
    report.push('\n');
    table::write_csv_strings(&dir.join("pazy_hump.csv"), &header, &rows)?;
    let chart = Chart::new(
        "Pazy wing: hump-flutter onset and offset",
        "root angle of attack [deg]",
        "speed [m/s]",
    )
    // Onset (lower) and offset (upper) bound the flutter region: one legend entry per source.
    .with_series(Series::new("flexwing onset/offset", onsets, Style::LinePoints).colored(0))
    .with_series(Series::new("", offsets, Style::LinePoints).colored(0))
    .with_series(
        Series::new(
            "UM/NAST JFS onset/offset",
            HUMP_AOA
                .iter()
                .zip(HUMP_JFS)
                .map(|(a, r)| (*a, r.0))
                .collect(),
            Style::Dashed,
        )
        .colored(1),
    )
    .with_series(
        Series::new(
            "",
            HUMP_AOA
                .iter()
                .zip(HUMP_JFS)
                .map(|(a, r)| (*a, r.1))
                .collect(),
            Style::Dashed,
        )
        .colored(1),
    )
    .with_series(
        Series::new(
            "experiment onset",
            HUMP_EXPERIMENT.iter().map(|e| (e.0, e.1)).collect(),
            Style::Points,
        )
        .colored(2),
    );
    plot::draw_png_svg(dir, "pazy_hump", &chart)?;
    Ok(json!(out))
}

/// Static aeroelastic sweeps (skin1, no gravity, JFS-2023 spanwise coefficients) at root angles
/// of attack of 5 and 7 degrees (AP, pazy_static_aeroelastic_sweep.csv): the experiment (skin1)
/// and UM/NAST strip theory with tip loss (JA-2023) as (speed [m/s], tip uz [% semispan], tip
/// twist [deg]).
const STATIC_AERO_EXPERIMENT_5: [(f64, f64, f64); 6] = [
    (20.0, 4.331544178, 0.1371640167),
    (25.0, 6.156135782, 0.4198536003),
    (30.0, 9.192982417, 0.686033384),
    (35.0, 12.21313005, 0.9962237125),
    (40.0, 16.14906093, 1.172431948),
    (45.0, 21.89812495, 1.811937836),
];
const STATIC_AERO_UM_NAST_5: [(f64, f64, f64); 6] = [
    (20.0, 4.22695051, 0.2674809959),
    (25.0, 6.770222265, 0.4309546936),
    (30.0, 10.00571158, 0.6423907887),
    (35.0, 13.97949677, 0.9080898135),
    (40.0, 18.7154787, 1.234560066),
    (45.0, 24.18886034, 1.627016909),
];
const STATIC_AERO_EXPERIMENT_7: [(f64, f64, f64); 3] = [
    (20.0, 6.800720804, 0.4445281105),
    (30.0, 14.41030038, 0.9547186345),
    (35.0, 18.63816476, 1.355184754),
];
const STATIC_AERO_UM_NAST_7: [(f64, f64, f64); 3] = [
    (20.0, 5.930373798, 0.3789545551),
    (30.0, 13.74489187, 0.9064409522),
    (35.0, 18.93617894, 1.27725199),
];

fn static_aero(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let mut rows = Vec::new();
    let mut out = serde_json::Map::new();
    let mut charts = Vec::new();
    for (alpha, experiment, um_nast) in [
        (
            5.0,
            &STATIC_AERO_EXPERIMENT_5[..],
            &STATIC_AERO_UM_NAST_5[..],
        ),
        (
            7.0,
            &STATIC_AERO_EXPERIMENT_7[..],
            &STATIC_AERO_UM_NAST_7[..],
        ),
    ] {
        let mut points = Vec::new();
        for &(u, exp_uz, exp_tw) in experiment {
            let mut d = with_spanwise(pazy_deck(true)?);
            d.set_root_aoa_deg(alpha);
            d.set_flight_speed(u);
            d.solver.load_steps = 10;
            let loaded = jobs::load(d, true, false)?;
            let run = jobs::static_analysis(&loaded)?;
            let (uz, twist) = tip_of(&run)?;
            let um = um_nast
                .iter()
                .find(|r| r.0 == u)
                .copied()
                .unwrap_or((u, f64::NAN, f64::NAN));
            rows.push(vec![
                format!("{alpha:.0}"),
                format!("{u:.0}"),
                format!("{uz:.2}"),
                format!("{:.2}", um.1),
                format!("{exp_uz:.2}"),
                format!("{twist:.2}"),
                format!("{:.2}", um.2),
                format!("{exp_tw:.2}"),
            ]);
            points.push((u, uz, twist));
        }
        charts.push(
            Chart::new(
                format!("Pazy wing at {alpha:.0} deg: static tip deflection (no gravity)"),
                "speed [m/s]",
                "tip uz [% semispan]",
            )
            .with_series(Series::new(
                "flexwing (JFS coefficients)",
                points.iter().map(|p| (p.0, p.1)).collect(),
                Style::LinePoints,
            ))
            .with_series(Series::new(
                "UM/NAST strip + tip loss",
                um_nast.iter().map(|r| (r.0, r.1)).collect(),
                Style::Dashed,
            ))
            .with_series(Series::new(
                "experiment",
                experiment.iter().map(|r| (r.0, r.1)).collect(),
                Style::Points,
            )),
        );
        out.insert(format!("aoa{alpha:.0}"), json!(points));
    }
    let header = [
        "root AoA [deg]",
        "speed [m/s]",
        "flexwing uz [% semispan]",
        "UM/NAST uz",
        "experiment uz",
        "flexwing twist [deg]",
        "UM/NAST twist",
        "experiment twist",
    ];
    let _ = writeln!(
        report,
        "## Static aeroelastic deflection (skin1, no gravity, JFS-2023 spanwise coefficients)\n\n\
         Tip deflection and elastic tip twist (nose up) against speed; UM/NAST is its strip theory \
         with tip loss (JA-2023). Figure: pazy_static_aero.png.\n"
    );
    report.push_str(&table::markdown_table(&header, &rows));
    report.push('\n');
    table::write_csv_strings(&dir.join("pazy_static_aero.csv"), &header, &rows)?;
    plot::draw_stacked_png_svg(
        dir,
        "pazy_static_aero",
        "Pazy wing: static aeroelastic sweeps",
        &charts,
    )?;
    Ok(serde_json::Value::Object(out))
}
