//! The analysis of one point: its output columns, the checks against the base model, and the
//! run on one point's deck by the [`crate::jobs`] function of the CLI command of the same name.

use super::{Analysis, PointStatus};
use crate::deck::Deck;
use crate::flutter::{self, InstabilityKind};
use crate::jobs;
use crate::model::Model;
use crate::study::first_flutter_onset;

/// A computed point.
pub(super) struct Done {
    pub status: PointStatus,
    pub outputs: Vec<Option<f64>>,
    pub message: String,
}

/// The named key points of a model with their nodes, in node order.
fn named_points(model: &Model) -> Vec<(String, usize)> {
    model
        .nodes
        .iter()
        .enumerate()
        .filter_map(|(j, n)| n.name.clone().map(|name| (name, j)))
        .collect()
}

/// The key points a static analysis reports.
fn static_points(points: &Option<Vec<String>>, model: &Model) -> Vec<String> {
    match points {
        Some(p) => p.clone(),
        None => named_points(model).into_iter().map(|(n, _)| n).collect(),
    }
}

/// The output columns of an analysis on a model.
pub(super) fn columns(analysis: &Analysis, model: &Model) -> Vec<String> {
    match analysis {
        Analysis::Static { points } => static_points(points, model)
            .iter()
            .flat_map(|p| ["u1", "u2", "u3"].map(|u| format!("{p}.{u}")))
            .collect(),
        Analysis::Modes { count, .. } => (1..=*count).map(|k| format!("omega{k}")).collect(),
        Analysis::Flutter { .. } => [
            "flutter_speed",
            "flutter_frequency",
            "flutter_tip_u3",
            "divergence_speed",
        ]
        .map(String::from)
        .to_vec(),
        Analysis::Trim { .. } => [
            "speed",
            "root_aoa_deg",
            "elevator_deg",
            "thrust_n",
            "tip_u3",
        ]
        .map(String::from)
        .to_vec(),
    }
}

/// Whether the analysis suits the model (the deck after the fixed overrides).
pub(super) fn check_analysis(
    analysis: &Analysis,
    model: &Model,
    deck: &Deck,
) -> Result<(), String> {
    let free = model.is_free_flying();
    match analysis {
        Analysis::Trim { .. } if model.trim.is_none() => Err(
            "a trim needs a free-flying aircraft (no clamped support, a [trim] table), such as \
             models/patil-aircraft.toml"
                .into(),
        ),
        Analysis::Trim { .. } => Ok(()),
        _ if free => Err(format!(
            "the model flies free: its steady state is a trim; use `type = \"trim\"`, or clamp \
             it (set = [\"supports.root=clamped\", \"trim.enabled=false\"]) for a {} analysis",
            analysis.name()
        )),
        Analysis::Static {
            points: Some(points),
        } => {
            let named = named_points(model);
            match points.iter().find(|p| !named.iter().any(|(n, _)| n == *p)) {
                Some(p) => Err(format!(
                    "points: unknown point `{p}`; the deck names {}",
                    named
                        .iter()
                        .map(|(n, _)| n.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                None => Ok(()),
            }
        }
        Analysis::Static { points: None } if named_points(model).is_empty() => {
            Err("the deck names no key point to report".into())
        }
        Analysis::Modes { count, aero, .. } => {
            if *aero {
                deck.require_airspeed().map_err(|e| e.to_string())?;
            }
            let unknowns = deck.size().unknowns(*aero);
            if 2 * count > unknowns {
                return Err(format!(
                    "count: the model has only {unknowns} unknowns, so at most {} modes",
                    unknowns / 2
                ));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Run the analysis on one point's deck through [`crate::jobs`] (the functions the CLI
/// commands and the Python package call); Err is a failed point with its reason.
pub(super) fn run(analysis: &Analysis, deck: &Deck, columns: &[String]) -> Result<Done, String> {
    let done = |outputs: Vec<Option<f64>>| Done {
        status: PointStatus::Ok,
        outputs,
        message: String::new(),
    };
    let text = |e: jobs::JobError| e.to_string();
    match analysis {
        Analysis::Static { points } => {
            let l = jobs::load(deck.clone(), true, false).map_err(text)?;
            let run = jobs::static_analysis(&l).map_err(text)?;
            let named = &run.output.report.points;
            let outputs = static_points(points, &l.model)
                .iter()
                .flat_map(|p| {
                    let u = named.iter().find(|k| &k.point == p).map(|k| k.displacement);
                    (0..3).map(move |k| u.map(|u| u[k]))
                })
                .collect();
            let mut d = done(outputs);
            if let Some(i) = &run.output.report.instability {
                d.message = format!("statically unstable: {i}");
            }
            Ok(d)
        }
        Analysis::Modes {
            count,
            deformed,
            aero,
        } => {
            let l = jobs::load(deck.clone(), *aero, false).map_err(text)?;
            let request = jobs::ModesRequest {
                count: *count,
                deformed: *deformed,
            };
            let run = jobs::modes_analysis(&l, request).map_err(text)?;
            // The oscillatory modes; statically unstable real roots (listed first) are noted.
            let unstable = run.output.unstable_roots;
            let mut outputs: Vec<Option<f64>> = run.modes[unstable..]
                .iter()
                .map(|m| Some(m.frequency))
                .collect();
            let found = outputs.len();
            outputs.resize(columns.len(), None);
            let mut d = done(outputs);
            let mut notes = Vec::new();
            if unstable > 0 {
                notes.push(format!("{unstable} statically unstable real root(s)"));
            }
            if found < *count {
                notes.push(format!("only {found} of {count} modes found"));
            }
            d.message = notes.join("; ");
            Ok(d)
        }
        Analysis::Flutter {
            from,
            to,
            step,
            linear,
            modes,
        } => {
            let request = jobs::FlutterRequest {
                speeds: flutter::speed_grid(*from, *to, *step),
                modes: *modes,
                linear: *linear,
                ..Default::default()
            };
            let r = jobs::flutter_analysis(deck.clone(), &request, &mut |_, _| {})
                .map_err(text)?
                .result;
            let onset = first_flutter_onset(&r);
            let divergence = r
                .crossings
                .iter()
                .filter(|c| c.kind == InstabilityKind::Divergence && c.onset)
                .map(|c| c.speed)
                .min_by(f64::total_cmp);
            let mut notes = Vec::new();
            if !r.failures.is_empty() {
                let speeds: Vec<String> = r.failures.iter().map(|(u, _)| format!("{u}")).collect();
                notes.push(format!(
                    "{} speeds failed ({} m/s; first error: {})",
                    r.failures.len(),
                    speeds.join(", "),
                    r.failures[0].1
                ));
            }
            if onset.is_some_and(|o| !o.refined) {
                notes.push("flutter speed not refined (grid value)".into());
            }
            notes.extend(r.warnings.iter().cloned());
            let unresolved = r.unresolved();
            if let Some(why) = &unresolved {
                notes.insert(0, format!("the stability answer is unknown: {why}"));
            }
            Ok(Done {
                status: if unresolved.is_some() {
                    PointStatus::Unresolved
                } else {
                    PointStatus::Ok
                },
                outputs: vec![
                    onset.map(|o| o.speed),
                    onset.map(|o| o.frequency),
                    onset.map(|o| o.tip_element),
                    divergence,
                ],
                message: notes.join("; "),
            })
        }
        Analysis::Trim { speed } => {
            let a = jobs::load_aircraft(deck.clone(), false).map_err(text)?;
            let speeds = speed.map(|u| vec![u]);
            let sweep = jobs::trim_analysis(&a, speeds.as_deref()).sweep;
            match (sweep.points.first(), sweep.failures.first()) {
                (Some(p), _) => Ok(done(vec![
                    Some(p.speed_m_s),
                    Some(p.root_aoa_deg),
                    p.elevator_deg,
                    p.thrust_n,
                    p.tip_displacement.map(|t| t[2]),
                ])),
                (None, Some(f)) => Err(f.error.clone()),
                (None, None) => Err("the trim returned nothing".into()),
            }
        }
    }
}
