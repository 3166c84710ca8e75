//! Scratch: boundary curves of the gravity wing in root angle of attack (development aid).
use flexwing::deck;
use flexwing::error::SolveError;
use flexwing::flutter::StabilityParams;
use flexwing::flutter_boundary::{boundary_curves, CurveParams};
use flexwing::system::SystemOptions;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (a, b) = (
        args.first().copied().unwrap_or(0.0),
        args.get(1).copied().unwrap_or(1.0),
    );
    let tip = std::env::var("TIPLOAD").is_ok();
    let family = |q: f64| -> Result<flexwing::Model, SolveError> {
        if tip {
            let mut d = deck::read_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &[]).unwrap();
            d.point_loads.push(deck::PointLoadInput {
                point: "tip".into(),
                force: [0.0, 0.0, q],
                moment: [0.0; 3],
                follower: false,
            });
            return d
                .to_model()
                .map_err(|e| SolveError::BadInput(e.to_string()));
        }
        let o = vec![
            "gravity.enabled=true".to_string(),
            format!("flight.root_aoa_deg={q:e}"),
        ];
        deck::parse_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &o)
            .and_then(|d| d.to_model())
            .map_err(|e| SolveError::BadInput(e.to_string()))
    };
    let mut params = CurveParams {
        range: (a, b),
        sweep: StabilityParams {
            speeds: if tip {
                (0..=60).map(|i| 10.0 + 0.5 * i as f64).collect()
            } else {
                (0..=70).map(|i| 5.0 + 0.5 * i as f64).collect()
            },
            modes: 5,
            ..Default::default()
        },
        ..Default::default()
    };
    params.sweep.steady.load_steps = 10;
    params.point.steady.load_steps = 10;
    let t = std::time::Instant::now();
    let c = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    if let Ok(v) = std::env::var("PROBE") {
        for q in v.split(',').map(|x| x.parse::<f64>().unwrap()) {
            let r = c.at(&family, &SystemOptions::default(), &params, q);
            println!(
                "probe {q}: {:?}",
                r.map(|v| v.iter().map(|b| (b.speed, b.frequency)).collect::<Vec<_>>())
            );
        }
        return;
    }
    println!("time {:?}", t.elapsed());
    for s in &c.sweeps {
        println!(
            "sweep q={} {}: {} crossings, unsolved {:?} failures {}",
            s.parameter,
            s.reason,
            s.crossings.len(),
            s.unsolved,
            s.failures.len()
        );
    }
    for (i, cv) in c.curves.iter().enumerate() {
        println!(
            "curve {i} {:?} {} points ends {:?}",
            cv.kind,
            cv.points.len(),
            cv.ends
        );
        for f in &cv.folds {
            println!("  fold {:?}", f);
        }
        if std::env::var("POINTS").is_ok() {
            for p in &cv.points {
                println!(
                    "   q={:.5} U={:.5} w={:.4} onset={} it={}",
                    p.parameter, p.speed, p.frequency, p.onset, p.iterations
                );
            }
        }
    }
    for q in (0..=20)
        .map(|i| 0.25 * i as f64)
        .chain([0.55, 0.6, 0.65, 0.7])
    {
        if q < a || q > b {
            continue;
        }
        let at = c
            .at(&family, &SystemOptions::default(), &params, q)
            .unwrap();
        let low = at
            .iter()
            .filter(|p| p.onset && p.kind == flexwing::flutter::InstabilityKind::Flutter)
            .map(|p| p.speed)
            .fold(f64::NAN, f64::min);
        println!(
            "q={q}: lowest onset {low:.10} all {:?}",
            at.iter()
                .map(|p| (p.speed, p.onset, p.curve))
                .collect::<Vec<_>>()
        );
    }
}
