//! `static --json` reports the derived section values (docs/deck.md "Sections").

use std::process::Command;

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("flexwing-usability-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `flexwing static DECK --json` in `dir`, require success, parse the JSON.
fn static_json(deck: &str, dir: &std::path::Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .args(["static", deck, "--json"])
        .current_dir(dir)
        .output()
        .expect("run flexwing");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-12), "{a} vs {b}");
}

#[test]
fn static_json_prints_the_sections_derived_values() {
    let dir = temp_dir("sections");
    // The shipped HALE wing (mu = 0.75, i11 = 0.1, i22 = 5e-4, i33 = 0.0995, chord 1 m, reference
    // axis 0.5) with the c.g. at 55 % chord and the inertias declared about the reference axis.
    let text = flexwing::deck::PATIL_WING.replace(
        "cg = [0.0, 0.0]",
        "cg_chord = 0.55\ninertia_about = \"reference_axis\"",
    );
    assert_ne!(text, flexwing::deck::PATIL_WING);
    std::fs::write(dir.join("wing.toml"), text).unwrap();
    let v = static_json("wing.toml", &dir);
    let sections = v["sections"].as_array().expect("a sections array");
    assert_eq!(sections.len(), 1);
    let s = &sections[0];
    assert_eq!(s["member"], "wing");
    assert_eq!(num(&s["mu"]), 0.75);
    // cg2 = (reference_axis - cg_chord) chord = (0.5 - 0.55) * 1 = -0.05 m (aft), cg3 = 0.
    close(num(&s["cg"][0]), -0.05);
    assert_eq!(num(&s["cg"][1]), 0.0);
    assert!(s["cg_convention"]
        .as_str()
        .unwrap()
        .contains("toward the leading edge"));
    // About the mass centre: mu cg2^2 = 0.75 * 0.0025 = 0.001875;
    // i11 = 0.1 - 0.001875 = 0.098125, i22 = 5e-4 (cg3 = 0), i33 = 0.0995 - 0.001875 = 0.097625.
    let c = &s["inertia_about_mass_centre"];
    close(num(&c["i11"]), 0.098125);
    close(num(&c["i22"]), 5.0e-4);
    close(num(&c["i33"]), 0.097625);
    assert_eq!(num(&c["i23"]), 0.0);
    // About the reference axis: the deck's values back.
    let r = &s["inertia_about_reference_axis"];
    close(num(&r["i11"]), 0.1);
    close(num(&r["i22"]), 5.0e-4);
    close(num(&r["i33"]), 0.0995);
    // Stiffnesses as given (Table 1 of Patil, Hodges & Cesnik 2001): EA, GA2, GA3 rigid (null).
    let k = &s["stiffness"]["shorthand"];
    assert_eq!(num(&k["GJ"]), 1.0e4);
    assert_eq!(num(&k["EI2"]), 2.0e4);
    assert_eq!(num(&k["EI3"]), 4.0e6);
    assert!(k["EA"].is_null());
    // Flexibility used: S44 = 1/GJ, S00 = 0 (rigid).
    assert_eq!(num(&s["compliance"][3][3]), 1.0e-4);
    assert_eq!(num(&s["compliance"][0][0]), 0.0);
}

#[test]
fn static_json_sections_default_to_the_mass_centre() {
    let dir = temp_dir("default");
    std::fs::write(dir.join("wing.toml"), flexwing::deck::PATIL_WING).unwrap();
    let v = static_json("wing.toml", &dir);
    let s = &v["sections"][0];
    // c.g. on the reference axis (models/patil-wing.toml): both inertias are the deck's i11 = 0.1.
    assert_eq!(num(&s["inertia_about_mass_centre"]["i11"]), 0.1);
    assert_eq!(num(&s["inertia_about_reference_axis"]["i11"]), 0.1);
    assert_eq!(num(&s["cg"][0]), 0.0);
}
