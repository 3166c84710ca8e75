//! Limit-cycle oscillations: march a free motion until it repeats itself, measure the cycle
//! (amplitude, frequency, period-to-period convergence), and follow it over flight speed,
//! starting each speed from the previous cycle (issue 10; the paper's Ref. 13 is the time-marched
//! LCO study of this wing).
//!
//! A cycle is the motion between two upward crossings of a probe signal (the tip's flatwise
//! displacement) through the middle of the previous cycle, with a hysteresis of a quarter of the
//! previous amplitude so that ripples of higher modes do not split a cycle. Peaks are placed by
//! a parabola through the three samples around them (error O(Δt⁴) instead of O(Δt²)). A
//! motion is a limit cycle when `settle_cycles` consecutive cycles each change amplitude and
//! period by less than `tolerance` relative: the report gives that change, so a reader sees how
//! settled the cycle is. A slowly growing or decaying linear motion changes by |σ| T per cycle
//! (σ its growth rate, T its period): with the default tolerance of 1e-3, a motion within
//! about 3e-3 1/s of neutral (0.01 m/s of the flutter speed of the Patil wing) cannot be told
//! from a cycle in the cycles marched; the measured growth rate is reported beside it. (Finer
//! is not always reachable: the Patil wing's cycle at 34 m/s keeps changing by 1.1e-4 per
//! cycle over 200 cycles.)

use crate::error::SolveError;
use crate::rotation::rotation_vector;
use crate::static_solve::{self, SteadyParams};
use crate::system::{Inputs, System};
use crate::transient::{release_along, roots_about, MarchState, Transient, TransientParams};

/// Where the motion is watched: the flatwise displacement u3 and the twist (rotation about a1)
/// of one element's centre, relative to the steady state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Probe {
    /// Element number (the tip element of a wing: the last one).
    pub element: usize,
}

impl Probe {
    /// The last element of the system (a wing's tip).
    pub fn tip(system: &System) -> Self {
        Self {
            element: system.n_elements().saturating_sub(1),
        }
    }

    /// (u3, twist) of the probe's element in state `x` [m, rad].
    pub fn read(&self, system: &System, x: &[f64]) -> (f64, f64) {
        let e = system.element_state(x, self.element);
        (e.u[2], rotation_vector(&e.theta)[0])
    }
}

/// Settings of a limit-cycle search.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LcoParams {
    /// The march (step, scheme, Newton); `steps` and `adaptive` are not used: the march runs in
    /// fixed steps until the cycle settles or `max_time` passes.
    pub march: TransientParams,
    /// Longest march at one speed [s].
    pub max_time: f64,
    /// Largest relative change of amplitude and of period from one cycle to the next for a
    /// settled cycle.
    pub tolerance: f64,
    /// Consecutive cycles that must each be within `tolerance`.
    pub settle_cycles: usize,
    /// A motion whose cycle amplitude (of u3) has fallen below this fraction of the largest
    /// cycle seen has decayed (the march stops).
    pub decay_ratio: f64,
    /// The amplitude of a release along the least-stable mode [m] (largest element-centre
    /// displacement), when a point does not start from the previous cycle.
    pub release_amplitude: f64,
    /// Where the motion is watched (None: the last element).
    pub probe: Option<Probe>,
}

impl Default for LcoParams {
    fn default() -> Self {
        Self {
            march: TransientParams::default(),
            max_time: 60.0,
            tolerance: 1e-3,
            settle_cycles: 5,
            decay_ratio: 1e-3,
            release_amplitude: 0.01,
            probe: None,
        }
    }
}

impl LcoParams {
    /// Checks of the settings before any march.
    pub fn check(&self) -> Result<(), SolveError> {
        let bad = |what: &str| Err(SolveError::BadInput(what.to_string()));
        if !(self.max_time.is_finite() && self.max_time > 0.0) {
            return bad("the longest march of a limit-cycle search must be positive and finite");
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return bad("the period-to-period tolerance of a limit cycle must be in (0, 1)");
        }
        if self.settle_cycles < 2 {
            return bad("a limit cycle needs at least 2 settled cycles to be called settled");
        }
        if !(self.decay_ratio > 0.0 && self.decay_ratio < 1.0) {
            return bad("the decay ratio of a limit-cycle search must be in (0, 1)");
        }
        if !(self.march.dt.is_finite() && self.march.dt > 0.0) {
            return bad("the time step of a limit-cycle search must be positive and finite");
        }
        if self.max_time / self.march.dt > 1e8 {
            return bad("a limit-cycle search of more than 1e8 steps: use a larger time step");
        }
        Ok(())
    }
}

/// One cycle of the probe signal.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Cycle {
    /// Time of the upward crossing that starts it [s].
    pub start: f64,
    /// Its length [s].
    pub period: f64,
    /// Half the peak-to-peak u3 of the probe [m].
    pub amplitude: f64,
    /// Half the peak-to-peak twist of the probe [rad].
    pub twist_amplitude: f64,
    /// The middle of the u3 extremes, relative to the steady state [m].
    pub mean: f64,
}

/// How a limit-cycle search ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum LcoOutcome {
    /// The cycle settled: `settle_cycles` cycles within the tolerance.
    LimitCycle,
    /// The motion decayed (below `decay_ratio` of its largest cycle): no cycle at this speed
    /// from this start.
    Decayed,
    /// `max_time` passed before the motion settled or decayed (see the growth rate: a motion
    /// still growing or decaying slowly, or one that does not repeat itself).
    NotSettled,
    /// A step failed (the error); the cycles before it stand.
    Failed(String),
}

impl LcoOutcome {
    /// A short name for tables: limit_cycle, decayed, not_settled, failed.
    pub fn name(&self) -> &'static str {
        match self {
            Self::LimitCycle => "limit_cycle",
            Self::Decayed => "decayed",
            Self::NotSettled => "not_settled",
            Self::Failed(_) => "failed",
        }
    }
}

/// The result of a limit-cycle search at one operating point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LimitCycle {
    /// How it ended.
    pub outcome: LcoOutcome,
    /// The cycles found, in order.
    pub cycles: Vec<Cycle>,
    /// The largest relative change of amplitude or period over the last `settle_cycles`
    /// cycles (None with fewer than two cycles).
    pub convergence: Option<f64>,
    /// The growth rate of the cycle amplitude over the last cycle, ln(A_k/A_{k−1})/T_k [1/s]
    /// (None with fewer than two cycles): about zero on a limit cycle, the linear growth rate
    /// of the least stable root for a small motion.
    pub growth_rate: Option<f64>,
    /// The growth rate while the motion was young, ln(A_5/A_3)/(t_5 − t_3) over the third to
    /// fifth cycles [1/s] (None with fewer than five): for a small release, the linear growth
    /// rate of the least stable root; its sign change over speed is the time-marched flutter
    /// onset.
    pub early_growth_rate: Option<f64>,
    /// Length of the march [s].
    pub time: f64,
    /// Steps marched.
    pub steps: usize,
    /// The march's end (to continue from, e.g. at the next speed).
    #[serde(skip)]
    pub end: MarchState,
}

impl LimitCycle {
    /// The last cycle (the settled one for a limit cycle).
    pub fn last(&self) -> Option<&Cycle> {
        self.cycles.last()
    }

    /// Frequency of the last cycle [rad/s].
    pub fn frequency(&self) -> Option<f64> {
        self.last().map(|c| 2.0 * std::f64::consts::PI / c.period)
    }
}

/// Splits a sampled signal into cycles (module docs). Pure signal processing.
#[derive(Debug, Clone)]
pub struct CycleTracker {
    /// The crossing level: the steady value, then the middle of the last cycle.
    level: f64,
    /// Hysteresis below the level that arms the next upward crossing.
    hysteresis: f64,
    armed: bool,
    last_crossing: Option<f64>,
    /// The last three samples (t, s, twist).
    window: Vec<(f64, f64, f64)>,
    /// Extremes of s and twist since the last crossing.
    high: f64,
    low: f64,
    twist_high: f64,
    twist_low: f64,
    cycles: Vec<Cycle>,
}

impl CycleTracker {
    /// A tracker whose first crossing level is `level` (the steady value of the signal).
    pub fn new(level: f64) -> Self {
        Self {
            level,
            hysteresis: 0.0,
            armed: false,
            last_crossing: None,
            window: Vec::with_capacity(3),
            high: f64::NEG_INFINITY,
            low: f64::INFINITY,
            twist_high: f64::NEG_INFINITY,
            twist_low: f64::INFINITY,
            cycles: Vec::new(),
        }
    }

    /// The cycles completed so far.
    pub fn cycles(&self) -> &[Cycle] {
        &self.cycles
    }

    /// Add the sample s(t) (and the twist); returns true when it completed a cycle.
    pub fn push(&mut self, t: f64, s: f64, twist: f64) -> bool {
        if self.window.len() == 3 {
            self.window.remove(0);
        }
        self.window.push((t, s, twist));
        // The samples themselves bound the extremes (a parabola refines an interior one).
        self.high = self.high.max(s);
        self.low = self.low.min(s);
        self.twist_high = self.twist_high.max(twist);
        self.twist_low = self.twist_low.min(twist);
        // Extremes: the middle of three samples, placed by a parabola.
        if let [(t0, s0, w0), (t1, s1, w1), (t2, s2, w2)] = self.window[..] {
            if (s1 >= s0 && s1 > s2) || (s1 <= s0 && s1 < s2) {
                let v = parabola_extreme([t0, t1, t2], [s0, s1, s2]);
                self.high = self.high.max(v);
                self.low = self.low.min(v);
            }
            if (w1 >= w0 && w1 > w2) || (w1 <= w0 && w1 < w2) {
                let v = parabola_extreme([t0, t1, t2], [w0, w1, w2]);
                self.twist_high = self.twist_high.max(v);
                self.twist_low = self.twist_low.min(v);
            }
        }
        let n = self.window.len();
        if n < 2 {
            return false;
        }
        let (tp, sp, _) = self.window[n - 2];
        if sp < self.level - self.hysteresis {
            self.armed = true;
        }
        if !(self.armed && sp < self.level && s >= self.level) {
            return false;
        }
        let crossing = tp + (t - tp) * (self.level - sp) / (s - sp);
        self.armed = false;
        let done = match self.last_crossing {
            Some(start) if self.high > self.low => {
                let amplitude = 0.5 * (self.high - self.low);
                let mean = 0.5 * (self.high + self.low);
                self.cycles.push(Cycle {
                    start,
                    period: crossing - start,
                    amplitude,
                    twist_amplitude: 0.5 * (self.twist_high - self.twist_low).max(0.0),
                    mean,
                });
                self.level = mean;
                self.hysteresis = 0.25 * amplitude;
                true
            }
            _ => false,
        };
        self.last_crossing = Some(crossing);
        self.high = f64::NEG_INFINITY;
        self.low = f64::INFINITY;
        self.twist_high = f64::NEG_INFINITY;
        self.twist_low = f64::INFINITY;
        done
    }

    /// The largest relative change of amplitude or period over the last `n` cycles (each
    /// against the one before), if there are n + 1 cycles.
    pub fn convergence(&self, n: usize) -> Option<f64> {
        let c = &self.cycles;
        if c.len() < 2 {
            return None;
        }
        let from = c.len().saturating_sub(n + 1);
        Some(
            c[from..]
                .windows(2)
                .map(|w| {
                    let da = (w[1].amplitude / w[0].amplitude - 1.0).abs();
                    let dt = (w[1].period / w[0].period - 1.0).abs();
                    da.max(dt)
                })
                .fold(0.0, f64::max),
        )
    }

    /// ln(A_5/A_3)/(t_5 − t_3) over the third to fifth cycles: the first carries the start's
    /// transient, and the second starts at a crossing of the steady level rather than of the
    /// middle of a cycle (a growing cycle's middle is off the steady level by about σT/4 of
    /// its amplitude, which moved the measured rate by 1.3e-3 relative on e^{σt} sin ωt).
    pub fn early_growth_rate(&self) -> Option<f64> {
        let c = self.cycles.get(2..5)?;
        Some((c[2].amplitude / c[0].amplitude).ln() / (c[2].start - c[0].start))
    }

    /// ln(A_k/A_{k−1})/T_k over the last cycle.
    pub fn growth_rate(&self) -> Option<f64> {
        match self.cycles.as_slice() {
            [.., a, b] => Some((b.amplitude / a.amplitude).ln() / b.period),
            _ => None,
        }
    }
}

/// The extreme value of the parabola through three samples (the middle one if they are
/// collinear).
fn parabola_extreme(t: [f64; 3], s: [f64; 3]) -> f64 {
    let (h0, h1) = (t[1] - t[0], t[2] - t[1]);
    // Divided differences: s(t) = s1 + d1 (t − t1) + d2 (t − t1)², d2 the curvature.
    let left = (s[1] - s[0]) / h0;
    let right = (s[2] - s[1]) / h1;
    let d2 = (right - left) / (h0 + h1);
    if d2 == 0.0 || !d2.is_finite() {
        return s[1];
    }
    let d1 = (left * h1 + right * h0) / (h0 + h1);
    s[1] - d1 * d1 / (4.0 * d2)
}

/// March the free motion from `start` with `march` until its cycle settles, it decays, a step
/// fails or `params.max_time` passes; `steady` is the steady state the probe is measured from.
/// `observe(t, x)` sees every step (t since the start of this search).
pub fn limit_cycle(
    march: &Transient,
    start: MarchState,
    steady: &[f64],
    params: &LcoParams,
    observe: &mut dyn FnMut(f64, &[f64]),
) -> Result<LimitCycle, SolveError> {
    params.check()?;
    let system = march.system();
    let probe = params.probe.unwrap_or_else(|| Probe::tip(system));
    if probe.element >= system.n_elements() {
        return Err(SolveError::BadInput(format!(
            "the LCO probe element {} does not exist (the model has {} elements)",
            probe.element,
            system.n_elements()
        )));
    }
    let (u0, w0) = probe.read(system, steady);
    let mut tracker = CycleTracker::new(0.0);
    let mut state = start;
    let t_start = state.time;
    let steps = (params.max_time / params.march.dt).ceil() as usize;
    let run = TransientParams {
        steps,
        adaptive: None,
        ..params.march
    };
    let mut largest = 0.0_f64;
    let mut outcome = LcoOutcome::NotSettled;
    let report = march.run_from(&mut state, &run, &mut |t, x| {
        observe(t - (t_start - march.inputs().time), x);
        let (u, w) = probe.read(system, x);
        if !tracker.push(t, u - u0, w - w0) {
            return true;
        }
        let a = tracker.cycles().last().map_or(0.0, |c| c.amplitude);
        largest = largest.max(a);
        if tracker.cycles().len() > params.settle_cycles
            && tracker
                .convergence(params.settle_cycles)
                .is_some_and(|c| c < params.tolerance)
        {
            outcome = LcoOutcome::LimitCycle;
            return false;
        }
        if a < params.decay_ratio * largest {
            outcome = LcoOutcome::Decayed;
            return false;
        }
        true
    })?;
    if let Some((_, e)) = report.failure {
        outcome = LcoOutcome::Failed(e.to_string());
    }
    Ok(LimitCycle {
        outcome,
        convergence: tracker.convergence(params.settle_cycles),
        growth_rate: tracker.growth_rate(),
        early_growth_rate: tracker.early_growth_rate(),
        cycles: tracker.cycles,
        time: state.time - t_start,
        steps: report.steps,
        end: state,
    })
}

/// A mode with |Re s| below this fraction of |s| has no aerodynamic damping (the edgewise mode of
/// a wing without profile drag, c_d0 = 0, is exactly neutral): it is neither the flutter mode
/// nor released, and it does not count in the linear growth rate of an [`LcoPoint`].
const UNDAMPED: f64 = 1e-9;

/// One speed of an LCO sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LcoPoint {
    /// Flight speed [m/s].
    pub speed: f64,
    /// The largest real part of the linearised roots about the steady state [1/s] (positive
    /// above the flutter speed), among the 8 lowest oscillatory modes with aerodynamic damping
    /// and the real roots.
    pub linear_growth_rate: Option<f64>,
    /// True if the march started from the previous speed's cycle, false for a release along
    /// the least-stable mode.
    pub continued: bool,
    /// The search (None if the steady state or the release failed: see `error`).
    pub result: Option<LimitCycle>,
    /// Why the point has no result.
    pub error: Option<String>,
}

impl LcoPoint {
    /// The settled cycle's (u3 amplitude, twist amplitude, frequency) if it is a limit cycle.
    pub fn settled(&self) -> Option<(f64, f64, f64)> {
        let r = self.result.as_ref()?;
        if r.outcome != LcoOutcome::LimitCycle {
            return None;
        }
        let c = r.last()?;
        Some((c.amplitude, c.twist_amplitude, r.frequency()?))
    }
}

/// An LCO sweep over `speeds` (in the order given: increasing to follow a branch up, decreasing
/// to follow a subcritical branch down to its fold). At each speed: the steady state (from the
/// previous one), the linearised roots, then a limit-cycle search that starts from the
/// previous speed's motion if it settled or was still going (and `continue_cycles`), else
/// from a release of
/// `params.release_amplitude` along the least-stable mode (of the 8 lowest oscillatory modes
/// with aerodynamic damping: the flutter mode near the flutter speed). A failed point is recorded with its
/// reason and the sweep goes on. `on_point` sees each point as it is done.
pub fn lco_sweep(
    system: &System,
    inputs: &Inputs,
    speeds: &[f64],
    steady: &SteadyParams,
    params: &LcoParams,
    continue_cycles: bool,
    on_point: &mut dyn FnMut(&LcoPoint),
) -> Result<Vec<LcoPoint>, SolveError> {
    params.check()?;
    let mut points: Vec<LcoPoint> = Vec::with_capacity(speeds.len());
    let mut guess: Option<Vec<f64>> = None;
    let mut previous_cycle: Option<MarchState> = None;
    for &speed in speeds {
        let at = inputs.at_speed(speed);
        let point = lco_point(
            system,
            &at,
            steady,
            params,
            &mut guess,
            previous_cycle.take().filter(|_| continue_cycles),
        );
        // A cycle that settled, or a motion still going (not settled within the march): its
        // end is on or near the attractor, the best start for the next speed.
        previous_cycle = point
            .result
            .as_ref()
            .filter(|r| matches!(r.outcome, LcoOutcome::LimitCycle | LcoOutcome::NotSettled))
            .filter(|r| r.last().is_some_and(|c| c.amplitude > 0.0))
            .map(|r| MarchState::start(at.time, r.end.state.clone()));
        on_point(&point);
        points.push(point);
    }
    Ok(points)
}

/// One point of [`lco_sweep`]; errors become the point's `error`.
fn lco_point(
    system: &System,
    inputs: &Inputs,
    steady: &SteadyParams,
    params: &LcoParams,
    guess: &mut Option<Vec<f64>>,
    from_cycle: Option<MarchState>,
) -> LcoPoint {
    let speed = inputs.flight.speed();
    let mut point = LcoPoint {
        speed,
        linear_growth_rate: None,
        continued: from_cycle.is_some(),
        result: None,
        error: None,
    };
    let attempt = || -> Result<(Option<f64>, LimitCycle, Vec<f64>), SolveError> {
        let x0 = static_solve::solve_at(system, inputs, steady, guess.as_deref())?.x;
        // The 8 lowest oscillatory modes (the stall law's roots come on top, heavily damped:
        // never the least stable) without the undamped ones.
        let (modes, unstable) = roots_about(system, inputs, &x0, 8)?;
        let modes: Vec<_> = modes
            .into_iter()
            .filter(|m| m.eigenvalue.re.abs() > UNDAMPED * m.eigenvalue.norm())
            .collect();
        let rate = modes
            .iter()
            .chain(&unstable)
            .map(|m| m.eigenvalue.re)
            .fold(f64::NEG_INFINITY, f64::max);
        let start = match from_cycle {
            Some(s) => s,
            None => {
                let least_stable = modes
                    .iter()
                    .max_by(|a, b| a.eigenvalue.re.total_cmp(&b.eigenvalue.re))
                    .ok_or_else(|| {
                        SolveError::Eigen(
                            "no aerodynamically damped mode of the structure among the lowest"
                                .into(),
                        )
                    })?;
                let x = release_along(system, &x0, &least_stable.vector, params.release_amplitude)?;
                MarchState::start(inputs.time, x)
            }
        };
        let march = Transient::at(system, inputs)?;
        let result = limit_cycle(&march, start, &x0, params, &mut |_, _| {})?;
        Ok((Some(rate), result, x0))
    };
    match attempt() {
        Ok((rate, result, x0)) => {
            point.linear_growth_rate = rate;
            point.result = Some(result);
            *guess = Some(x0);
        }
        Err(e) => point.error = Some(e.to_string()),
    }
    point
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sampled_sine_gives_its_amplitude_period_and_mean() {
        // s = 0.3 + 0.2 sin(2π t / 0.7) sampled at 40 per period. The parabola through three
        // samples misses the peak by about (2π/40)⁴/72 ≈ 8e-6 relative; a raw sample by up to
        // (π/40)²/2 = 3e-3. The period is exact: crossings sit at the same phase every cycle.
        let (a, p, m) = (0.2, 0.7, 0.3);
        let mut tr = CycleTracker::new(m);
        let dt = p / 40.0;
        for k in 0..400 {
            let t = k as f64 * dt;
            let s = m + a * (2.0 * std::f64::consts::PI * t / p).sin();
            tr.push(t, s, 0.5 * (s - m));
        }
        let c = tr.cycles();
        assert!(c.len() >= 8, "{}", c.len());
        for cy in &c[1..] {
            assert!((cy.amplitude - a).abs() < 1e-4 * a, "{cy:?}");
            assert!((cy.period - p).abs() < 1e-9, "{cy:?}");
            assert!((cy.mean - m).abs() < 1e-4 * a, "{cy:?}");
            assert!((cy.twist_amplitude - 0.5 * a).abs() < 1e-4 * a, "{cy:?}");
        }
        assert!(tr.convergence(5).unwrap() < 1e-6);
        assert!(tr.growth_rate().unwrap().abs() < 1e-6);
    }

    #[test]
    fn a_growing_oscillation_reports_its_growth_rate() {
        // e^{σt} sin(ωt): the amplitude ratio of successive cycles is e^{σT}.
        let (sigma, p) = (0.15, 0.5);
        let mut tr = CycleTracker::new(0.0);
        let dt = p / 200.0;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let s = (sigma * t).exp() * (2.0 * std::f64::consts::PI * t / p).sin();
            tr.push(t, s, 0.0);
        }
        let g = tr.growth_rate().unwrap();
        assert!((g - sigma).abs() < 1e-3 * sigma, "{g}");
        let g = tr.early_growth_rate().unwrap();
        assert!((g - sigma).abs() < 1e-3 * sigma, "{g}");
        // Not settled: each cycle grows by e^{σT} − 1 = 7.8 %.
        assert!(tr.convergence(5).unwrap() > 0.07);
    }

    #[test]
    fn ripples_of_a_higher_mode_do_not_split_a_cycle() {
        // A 9x faster ripple of 10 % amplitude crosses the level several times per cycle;
        // the hysteresis keeps one cycle per period.
        let p = 1.0;
        let mut tr = CycleTracker::new(0.0);
        let dt = p / 500.0;
        for k in 0..5000 {
            let t = k as f64 * dt;
            let w = 2.0 * std::f64::consts::PI * t / p;
            tr.push(t, w.sin() + 0.1 * (9.0 * w).sin(), 0.0);
        }
        // 10 periods; the signal starts on the level, so the first crossing that counts is
        // at t = 1 (a crossing needs the signal below the level first): 8 whole cycles.
        let c = tr.cycles();
        assert_eq!(c.len(), 8, "{c:?}");
        for cy in &c[1..] {
            assert!((cy.period - p).abs() < 1e-6, "{cy:?}");
        }
    }

    #[test]
    fn parabola_extreme_is_exact_on_a_parabola() {
        let f = |t: f64| 2.0 - 3.0 * (t - 0.37) * (t - 0.37);
        let t = [0.1, 0.3, 0.6];
        let v = parabola_extreme(t, [f(t[0]), f(t[1]), f(t[2])]);
        assert!((v - 2.0).abs() < 1e-14, "{v}");
    }
}
