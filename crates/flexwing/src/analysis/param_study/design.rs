//! The points of a design: grid (full factorial), list, Latin hypercube.

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// The parameters varied and how.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Design {
    /// Every combination of the axes' values; point index in row-major order (the first axis
    /// varies slowest, the last fastest, like nested loops in the order written).
    Grid(Vec<GridAxis>),
    /// Explicit points: `points[k][j]` is the value of `paths[j]` at point k.
    List {
        /// The deck paths.
        paths: Vec<String>,
        /// One value per path for each point.
        points: Vec<Vec<f64>>,
    },
    /// A Latin hypercube of `count` points: each range split into `count` equal strata, one
    /// point in each stratum of each range, deterministic from `seed`.
    Lhs {
        /// Number of points.
        count: usize,
        /// Seed of the generator (PCG64, `rand_pcg::Pcg64::seed_from_u64`).
        seed: u64,
        /// The ranges.
        ranges: Vec<LhsRange>,
    },
}

/// One axis of a grid.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GridAxis {
    /// The deck path (`--set` notation).
    pub path: String,
    /// Its values, in order.
    pub values: Vec<f64>,
}

/// One range of a Latin hypercube.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LhsRange {
    /// The deck path (`--set` notation).
    pub path: String,
    /// Lower end.
    pub from: f64,
    /// Upper end (greater than `from`).
    pub to: f64,
}

impl Design {
    /// The deck paths the design varies, in column order.
    pub fn paths(&self) -> Vec<String> {
        match self {
            Design::Grid(axes) => axes.iter().map(|a| a.path.clone()).collect(),
            Design::List { paths, .. } => paths.clone(),
            Design::Lhs { ranges, .. } => ranges.iter().map(|r| r.path.clone()).collect(),
        }
    }

    /// Every point: one value per path, in index order.
    pub fn points(&self) -> Vec<Vec<f64>> {
        match self {
            Design::Grid(axes) => grid_points(axes),
            Design::List { points, .. } => points.clone(),
            Design::Lhs {
                count,
                seed,
                ranges,
            } => latin_hypercube(*count, *seed, ranges),
        }
    }
}

fn grid_points(axes: &[GridAxis]) -> Vec<Vec<f64>> {
    let total: usize = axes.iter().map(|a| a.values.len()).product();
    (0..total)
        .map(|mut k| {
            // Digits of k in the mixed radix of the axes, the last axis least significant.
            let mut point = vec![0.0; axes.len()];
            for (j, axis) in axes.iter().enumerate().rev() {
                let n = axis.values.len();
                point[j] = axis.values[k % n];
                k /= n;
            }
            point
        })
        .collect()
}

/// A uniform draw in [0, 1): the top 53 bits of the next output.
fn unit(rng: &mut Pcg64) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform integer in 0..n (n > 0), without modulo bias (rejection of the short last block).
fn below(rng: &mut Pcg64, n: u64) -> u64 {
    let zone = u64::MAX - u64::MAX % n;
    loop {
        let v = rng.next_u64();
        if v < zone {
            return v % n;
        }
    }
}

/// Range by range: a random permutation of the strata (Fisher-Yates), then one uniform
/// position inside each point's stratum.
fn latin_hypercube(count: usize, seed: u64, ranges: &[LhsRange]) -> Vec<Vec<f64>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut points = vec![vec![0.0; ranges.len()]; count];
    for (j, r) in ranges.iter().enumerate() {
        let mut strata: Vec<usize> = (0..count).collect();
        for i in (1..count).rev() {
            strata.swap(i, below(&mut rng, i as u64 + 1) as usize);
        }
        let width = (r.to - r.from) / count as f64;
        for (point, &s) in points.iter_mut().zip(&strata) {
            point[j] = r.from + width * (s as f64 + unit(&mut rng));
        }
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_row_major_with_the_last_axis_fastest() {
        let d = Design::Grid(vec![
            GridAxis {
                path: "a".into(),
                values: vec![1.0, 2.0],
            },
            GridAxis {
                path: "b".into(),
                values: vec![10.0, 20.0, 30.0],
            },
        ]);
        let p = d.points();
        assert_eq!(p.len(), 6);
        assert_eq!(p[0], vec![1.0, 10.0]);
        assert_eq!(p[2], vec![1.0, 30.0]);
        assert_eq!(p[3], vec![2.0, 10.0]);
        assert_eq!(p[5], vec![2.0, 30.0]);
    }

    #[test]
    fn latin_hypercube_has_one_point_per_stratum_of_every_range() {
        let ranges = [
            LhsRange {
                path: "a".into(),
                from: 5e3,
                to: 2e4,
            },
            LhsRange {
                path: "b".into(),
                from: -1.0,
                to: 3.0,
            },
        ];
        for count in [1, 2, 7, 50] {
            let p = latin_hypercube(count, 42, &ranges);
            assert_eq!(p.len(), count);
            for (j, r) in ranges.iter().enumerate() {
                let mut strata: Vec<usize> = p
                    .iter()
                    .map(|x| ((x[j] - r.from) / (r.to - r.from) * count as f64).floor() as usize)
                    .collect();
                strata.sort_unstable();
                assert_eq!(
                    strata,
                    (0..count).collect::<Vec<_>>(),
                    "range {j}, {count} points"
                );
            }
        }
    }

    #[test]
    fn latin_hypercube_depends_on_the_seed_only() {
        let ranges = [LhsRange {
            path: "a".into(),
            from: 0.0,
            to: 1.0,
        }];
        assert_eq!(
            latin_hypercube(20, 7, &ranges),
            latin_hypercube(20, 7, &ranges)
        );
        assert_ne!(
            latin_hypercube(20, 7, &ranges),
            latin_hypercube(20, 8, &ranges)
        );
    }

    #[test]
    fn bounded_draws_cover_their_range() {
        let mut rng = Pcg64::seed_from_u64(1);
        let mut seen = [false; 5];
        for _ in 0..200 {
            seen[below(&mut rng, 5) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        assert!((0..1000).all(|_| (0.0..1.0).contains(&unit(&mut rng))));
    }
}
