//! Structural studies in vacuo: Table 2 (linear frequencies and convergence) and Fig. 4.

use super::*;

pub(super) fn table2(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let corrected = SystemOptions::in_vacuo();
    let plain = SystemOptions {
        bending_correction: false,
        aerodynamics: false,
        ..Default::default()
    };
    let meshes = [8usize, 16, 32, 64];
    let mut conv = Vec::new();
    for &n in &meshes {
        let m = wing(n)?;
        let fc = study::undeformed_frequencies(&m, &corrected)
            .with_context(|| format!("Table 2, {n} elements"))?
            .as_table2();
        let fp = study::undeformed_frequencies(&m, &plain)
            .with_context(|| format!("Table 2, {n} elements, plain"))?
            .as_table2();
        conv.push((n, fc, fp));
    }
    let exact = exact_of(&wing(8)?).as_table2();
    let (_, f8, p8) = conv[0];
    let rows: Vec<Vec<String>> = (0..5)
        .map(|k| {
            vec![
                MODE_NAMES[k].to_string(),
                format!("{:.3}", f8[k]),
                format!("{:.3}", PAPER_TABLE2[k]),
                format!("{:.3}", exact[k]),
                pct(f8[k], exact[k]),
                pct(PAPER_TABLE2[k], PAPER_EXACT[k]),
                format!("{:.3}", p8[k]),
                pct(p8[k], exact[k]),
            ]
        })
        .collect();
    let header = [
        "mode",
        "flexwing",
        "paper",
        "exact",
        "flexwing err %",
        "paper err %",
        "plain element",
        "plain err %",
    ];
    let _ = writeln!(
        report,
        "## Table 2: linear frequencies (rad/s), 8 elements\n"
    );
    report.push_str(&table::markdown_table(&header, &rows));
    let _ = writeln!(
        report,
        "\n`flexwing` uses the weakest-form element with the ΔL²/12 bending correction (default); \
         `plain element` is the element without it (`--plain-element`). Exact: closed-form cantilever \
         frequencies from the section data.\n"
    );
    table::write_csv_strings(&dir.join("table2.csv"), &header, &rows)?;
    // Convergence.
    let mut crow = Vec::new();
    let mut csv = Vec::new();
    for (n, fc, fp) in &conv {
        let mut r = vec![n.to_string(), "corrected".into()];
        r.extend((0..5).map(|k| format!("{:.4} ({})", fc[k], pct(fc[k], exact[k]))));
        crow.push(r);
        let mut r = vec![n.to_string(), "plain".into()];
        r.extend((0..5).map(|k| format!("{:.4} ({})", fp[k], pct(fp[k], exact[k]))));
        crow.push(r);
        for (kind, f) in [("corrected", fc), ("plain", fp)] {
            let mut r = vec![n.to_string(), kind.to_string()];
            r.extend(f.iter().map(|v| format!("{v}")));
            csv.push(r);
        }
    }
    let _ = writeln!(
        report,
        "### Mesh convergence (rad/s, error vs exact in %)\n"
    );
    report.push_str(&table::markdown_table(
        &[
            "elements", "element", "flat 1", "flat 2", "flat 3", "torsion", "edgewise",
        ],
        &crow,
    ));
    report.push('\n');
    table::write_csv_strings(
        &dir.join("table2_convergence.csv"),
        &[
            "elements",
            "element",
            "flatwise1",
            "flatwise2",
            "flatwise3",
            "torsion1",
            "edgewise1",
        ],
        &csv,
    )?;
    Ok(json!({
        "elements8": f8, "elements8_plain": p8, "paper": PAPER_TABLE2, "exact": exact,
        "convergence": conv.iter().map(|(n, fc, fp)| json!({"elements": n, "corrected": fc, "plain": fp})).collect::<Vec<_>>(),
    }))
}

pub(super) fn fig4(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let d = builtin_wing()?;
    let m = d.to_model()?;
    let tip = m
        .node_by_name("tip")
        .context("the built-in wing has no point named tip")?;
    let loads: Vec<f64> = (0..=40).map(|i| i as f64).collect();
    let count = 5;
    let sweep = study::tip_load_sweep(
        &m,
        &SystemOptions::in_vacuo(),
        tip,
        Vector3::z(),
        &loads,
        count,
        &d.steady_params(),
    )?;
    for (load, e) in &sweep.failures {
        eprintln!("warning: Fig. 4 point at tip load {load} N failed: {e}");
    }
    let first = sweep.points.first().context("Fig. 4: no point converged")?;
    let labels: Vec<String> = (0..count)
        .map(|k| format!("mode {} ({} at 0 N)", k + 1, first.kinds[k].name()))
        .collect();
    let mut header = vec![
        "tip_load_N".to_string(),
        "tip_u1_m".into(),
        "tip_u2_m".into(),
        "tip_u3_m".into(),
        "last_element_centre_u3_m".into(),
    ];
    header.extend((0..count).map(|k| format!("omega{}_rad_s", k + 1)));
    let rows: Vec<Vec<f64>> = sweep
        .points
        .iter()
        .map(|p| {
            let mut r = vec![
                p.load,
                p.tip_displacement[0],
                p.tip_displacement[1],
                p.tip_displacement[2],
                p.tip_element_displacement[2],
            ];
            r.extend(&p.frequencies);
            r
        })
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    table::write_csv(&dir.join("fig4.csv"), &h, &rows)?;
    let mut chart = Chart::new(
        "Fig. 4: natural frequencies vs static tip displacement (tip load 0-40 N, no gravity)",
        "tip displacement u3 at the last element's centre [m]",
        "frequency [rad/s]",
    );
    for (k, label) in labels.iter().enumerate() {
        chart = chart.with_series(Series::new(
            label.clone(),
            sweep
                .points
                .iter()
                .map(|p| (p.tip_element_displacement[2], p.frequencies[k]))
                .collect(),
            Style::Line,
        ));
    }
    for (k, paper) in crate::paper_data::FIG4_FREQUENCIES.iter().enumerate() {
        let label = if k == 0 { "paper (digitised)" } else { "" };
        chart = chart.with_series(Series::new(label, paper.to_vec(), Style::Points).colored(k));
    }
    plot::draw_png_svg(dir, "fig4", &chart)?;
    let _ = writeln!(
        report,
        "## Fig. 4: frequencies vs tip displacement ({} elements)\n",
        m.elements.len()
    );
    let pick: Vec<&study::TipLoadPoint> = sweep
        .points
        .iter()
        .filter(|p| (p.load as i64) % 10 == 0)
        .collect();
    let mut hdr = vec![
        "tip load [N]".to_string(),
        "tip u3 [m]".into(),
        "last element centre u3 [m]".into(),
    ];
    hdr.extend(labels.iter().cloned());
    hdr.push("paper torsion [rad/s]".into());
    let rows: Vec<Vec<String>> = pick
        .iter()
        .map(|p| {
            let mut r = vec![
                format!("{:.0}", p.load),
                format!("{:.3}", p.tip_displacement[2]),
                format!("{:.3}", p.tip_element_displacement[2]),
            ];
            r.extend(p.frequencies.iter().map(|f| format!("{f:.3}")));
            r.push(
                interpolate(
                    crate::paper_data::FIG4_FREQUENCIES[2],
                    p.tip_element_displacement[2],
                )
                .map_or("-".into(), |f| format!("{f:.2}")),
            );
            r
        })
        .collect();
    let h: Vec<&str> = hdr.iter().map(String::as_str).collect();
    report.push_str(&table::markdown_table(&h, &rows));
    let _ = writeln!(
        report,
        "\nPaper: the flatwise modes are unaffected while the torsion mode couples with edgewise bending \
         and its frequency drops steeply with tip displacement. Paper values: Fig. 4 as digitised by AeroBeams.jl, \
         against the displacement of the last element's centre (the paper's measure, docs/theory-notes.md). \
         Figure: fig4.png / fig4.svg, data: fig4.csv.\n"
    );
    Ok(json!({
        "points": sweep.points.iter().map(|p| json!({"load": p.load, "tip_u3": p.tip_displacement[2], "last_element_centre_u3": p.tip_element_displacement[2], "frequencies": p.frequencies})).collect::<Vec<_>>(),
        "failures": sweep.failures.iter().map(|(l, e)| json!({"load": l, "error": e.to_string()})).collect::<Vec<_>>(),
    }))
}
