//! Hydraulic supply: a fixed-displacement pump with open-centre valves (R520S), or a
//! pressure-compensated variable pump with closed-centre valves (ST14), solved
//! together with the cylinders it feeds.
//!
//! Open centre: the pump's flow, set by engine speed, passes through the valves'
//! centre bypass until spools open; the pump pressure rises until bypass flow plus
//! actuator flows equal pump flow, so actuators that move at once share the flow and
//! a heavy load slows its cylinder. If that pressure would exceed the main relief,
//! the excess flow dumps over it and a cylinder that still cannot move stalls there.
//! Closed centre: the compensator holds a set pressure at any flow up to the pump's
//! maximum; only when the actuators ask for more does the pressure sag.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;
use crate::hydraulic_cylinder::{CylinderParams, Load, Metering, Solution};
use crate::root;

/// How the supply finds the pressure at which its flows balance (open centre: pump
/// flow against bypass and actuators; closed centre: a saturated pump against the
/// actuators). Both find the pressure to under 1 Pa; they give the same
/// trajectories to that tolerance, not the same bits, so the choice is part of what
/// an env does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureSolve {
    /// Regula falsi (Illinois) on [tank, relief] from scratch at each step: about
    /// ten evaluations of the actuators' flows (`root::bracketed`). The default.
    #[default]
    Bracketed,
    /// Newton's method from the last step's pressure with the flows' slopes, kept
    /// inside the same bracket: about two evaluations (`root::newton`).
    Newton,
}

impl PressureSolve {
    /// The names a config gives.
    pub const NAMES: [&'static str; 2] = ["bracketed", "newton"];

    /// The solve of a config name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "bracketed" => Some(PressureSolve::Bracketed),
            "newton" => Some(PressureSolve::Newton),
            _ => None,
        }
    }
}

/// How one step searches for its pressure: the method, and where Newton starts [Pa].
#[derive(Debug, Clone, Copy)]
pub struct Search {
    /// The method.
    pub method: PressureSolve,
    /// The pressure the last step found [Pa].
    pub guess_pa: f64,
}

/// Which supply the machine has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SupplyParams {
    /// Fixed-displacement pump and open-centre valves.
    OpenCentre {
        /// Pump displacement [m^3/rad] (volume per radian of engine shaft).
        displacement_m3_per_rad: f64,
        /// Centre-bypass orifice coefficient with all spools centred [m^3 s^-1 Pa^-0.5].
        bypass_coefficient: f64,
        /// Metering opening at which the centre bypass has fully closed [-]; it
        /// closes quadratically up to there.
        bypass_closed_at: f64,
        /// Main relief valve setting [Pa].
        relief_pa: f64,
    },
    /// Pressure-compensated variable pump and closed-centre valves.
    ClosedCentre {
        /// Compensator (standby and working) pressure [Pa].
        pressure_pa: f64,
        /// Maximum pump displacement [m^3/rad].
        max_displacement_m3_per_rad: f64,
    },
}

impl SupplyParams {
    /// Checks ranges; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        match self {
            SupplyParams::OpenCentre { displacement_m3_per_rad, bypass_coefficient, bypass_closed_at, relief_pa } => {
                check::positive(&check::path(prefix, "displacement_m3_per_rad"), *displacement_m3_per_rad, 1e-3)?;
                check::positive(&check::path(prefix, "bypass_closed_at"), *bypass_closed_at, 1.0)?;
                check::positive(&check::path(prefix, "bypass_coefficient"), *bypass_coefficient, 1.0)?;
                check::positive(&check::path(prefix, "relief_pa"), *relief_pa, 1e8)?;
            }
            SupplyParams::ClosedCentre { pressure_pa, max_displacement_m3_per_rad } => {
                check::positive(&check::path(prefix, "pressure_pa"), *pressure_pa, 1e8)?;
                check::positive(&check::path(prefix, "max_displacement_m3_per_rad"), *max_displacement_m3_per_rad, 1e-3)?;
            }
        }
        Ok(())
    }

    /// The highest pressure the supply can deliver [Pa].
    pub fn max_pressure(&self) -> f64 {
        match self {
            SupplyParams::OpenCentre { relief_pa, .. } => *relief_pa,
            SupplyParams::ClosedCentre { pressure_pa, .. } => *pressure_pa,
        }
    }
}

/// One actuator the supply feeds.
#[derive(Debug, Clone, Copy)]
pub struct Actuator<'a> {
    /// The cylinder.
    pub cylinder: &'a CylinderParams,
    /// Metering opening in [-1, 1].
    pub opening: f64,
    /// Valve coefficient at full opening [m^3 s^-1 Pa^-0.5].
    pub flow_coefficient: f64,
    /// Load on the rod.
    pub load: Load,
    /// Current extension [m].
    pub extension: f64,
}

/// The actuators' cylinders under their openings and loads, before the pressure is known.
#[inline]
fn meterings<'a, const N: usize>(acts: &[Actuator<'a>; N], tank_pa: f64) -> [Metering<'a>; N] {
    std::array::from_fn(|i| {
        let a = &acts[i];
        Metering::new(a.cylinder, a.opening, a.flow_coefficient, tank_pa, &a.load, a.extension)
    })
}

/// Every actuator solved whole at `supply_pa` [Pa].
#[inline]
fn solve_all<const N: usize>(m: &[Metering; N], supply_pa: f64) -> [Solution; N] {
    std::array::from_fn(|i| m[i].solve(supply_pa))
}

/// Flow the actuators draw at `supply_pa` [m^3/s], summed in their order, as the sum
/// of their whole solutions' `supply_flow` would be.
#[inline]
fn flow_at<const N: usize>(m: &[Metering; N], supply_pa: f64) -> f64 {
    m.iter().fold(0.0, |flow, m| flow + m.supply_flow(supply_pa))
}

/// `flow_at` and its slope with the pressure [m^3 s^-1 Pa^-1].
#[inline]
fn flow_slope_at<const N: usize>(m: &[Metering; N], supply_pa: f64) -> (f64, f64) {
    m.iter().fold((0.0, 0.0), |(flow, slope), m| {
        let (q, dq) = m.supply_flow_slope(supply_pa);
        (flow + q, slope + dq)
    })
}

/// Supply pressure and the actuators' solutions at the given engine speed [rad/s].
/// A pressure search asks each trial pressure only for the flow drawn
/// (`Metering::supply_flow`), and its slope for Newton's; the actuators are solved
/// whole at the pressure found.
pub fn solve<const N: usize>(
    params: &SupplyParams,
    search: Search,
    engine_speed: f64,
    tank_pa: f64,
    acts: &[Actuator; N],
) -> (f64, [Solution; N]) {
    let m = meterings(acts, tank_pa);
    match params {
        SupplyParams::OpenCentre { displacement_m3_per_rad, bypass_coefficient, bypass_closed_at, relief_pa } => {
            let q_pump = displacement_m3_per_rad * engine_speed;
            let max_open = acts.iter().fold(0.0f64, |m, a| m.max(a.opening.abs()));
            // The centre passage closes over the first part of the metering travel
            // (fully at `bypass_closed_at`), so pressure builds as the spool opens and
            // a loaded cylinder starts moving later than a light one.
            let k_bypass = bypass_coefficient * (1.0 - max_open / bypass_closed_at).max(0.0).powi(2);
            let excess_of = |q: f64, p: f64| q + k_bypass * (p - tank_pa).max(0.0).sqrt() - q_pump;
            let excess_slope = |p: f64| {
                let (q, slope) = flow_slope_at(&m, p);
                let head = (p - tank_pa).max(0.0).sqrt();
                (q + k_bypass * head - q_pump, slope + 0.5 * k_bypass / head)
            };
            // Newton's first trial is the last step's pressure: where the excess is
            // already positive there, the root lies below it (the excess rises with
            // pressure), so the relief need not be tried; the search then takes the
            // same trials as from the relief's check, to the bit.
            let (guess, relief) = (search.guess_pa, *relief_pa);
            let at_guess = (search.method == PressureSolve::Newton && guess > tank_pa && guess < relief).then(|| excess_slope(guess));
            if let Some(at) = at_guess.filter(|(excess, _)| *excess > 0.0) {
                let p = root::newton_from(tank_pa, relief, guess, at, excess_slope);
                return (p, solve_all(&m, p));
            }
            // Flow delivered rises with pressure; find where it equals pump flow. At
            // the relief every actuator is stalled or slowed and the excess dumps.
            let excess_at_relief = excess_of(flow_at(&m, relief), relief);
            if excess_at_relief <= 0.0 {
                return (relief, solve_all(&m, relief));
            }
            let p = match (search.method, at_guess) {
                (PressureSolve::Newton, Some(at)) => root::newton_from(tank_pa, relief, guess, at, excess_slope),
                (PressureSolve::Newton, None) => root::newton(tank_pa, relief, guess, excess_slope),
                (PressureSolve::Bracketed, _) => root::bracketed(tank_pa, (relief, excess_at_relief), |p| excess_of(flow_at(&m, p), p)),
            };
            (p, solve_all(&m, p))
        }
        SupplyParams::ClosedCentre { pressure_pa, max_displacement_m3_per_rad } => {
            let q_max = max_displacement_m3_per_rad * engine_speed;
            // Mostly the pump keeps up: the solutions at the set pressure are the answer.
            let sols = solve_all(&m, *pressure_pa);
            let q = sols.iter().fold(0.0, |flow, s| flow + s.supply_flow);
            if q <= q_max {
                return (*pressure_pa, sols);
            }
            // Demand beyond the pump's maximum flow: pressure sags until flow matches.
            let p = match search.method {
                PressureSolve::Bracketed => root::bracketed(tank_pa, (*pressure_pa, q - q_max), |p| flow_at(&m, p) - q_max),
                PressureSolve::Newton => root::newton(tank_pa, *pressure_pa, search.guess_pa, |p| {
                    let (q, slope) = flow_slope_at(&m, p);
                    (q - q_max, slope)
                }),
            };
            (p, solve_all(&m, p))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BRACKETED: Search = Search { method: PressureSolve::Bracketed, guess_pa: 0.0 };

    fn cyl() -> CylinderParams {
        CylinderParams { count: 1, bore_m: 0.08, rod_m: 0.045, stroke_m: 0.5, port_relief_pa: 24e6, relief_flow_gain: 1e-11 }
    }

    fn open_centre() -> SupplyParams {
        SupplyParams::OpenCentre { displacement_m3_per_rad: 2.4e-6, bypass_coefficient: 1e-6, bypass_closed_at: 0.5, relief_pa: 21e6 }
    }

    fn act(c: &CylinderParams, opening: f64, force: f64) -> Actuator<'_> {
        Actuator { cylinder: c, opening, flow_coefficient: 5e-7, load: Load { force, ..Default::default() }, extension: 0.2 }
    }

    #[test]
    fn open_centre_shares_flow_between_actuators() {
        let c = cyl();
        let (_, alone) = solve(&open_centre(), BRACKETED, 280.0, 0.3e6, &[act(&c, 1.0, 20e3), act(&c, 0.0, 20e3)]);
        let (_, both) = solve(&open_centre(), BRACKETED, 280.0, 0.3e6, &[act(&c, 1.0, 20e3), act(&c, 1.0, 20e3)]);
        assert!(both[0].velocity < 0.7 * alone[0].velocity, "{} vs {}", both[0].velocity, alone[0].velocity);
        // All pump flow goes to the one open actuator when the bypass is closed.
        let q_pump = 2.4e-6 * 280.0;
        assert!((alone[0].supply_flow - q_pump).abs() < 1e-3 * q_pump);
    }

    #[test]
    fn open_centre_stalls_at_relief() {
        let c = cyl();
        // 110 kN: above what 21 MPa lifts (105 kN), below what the 24 MPa port relief holds.
        let (p, s) = solve(&open_centre(), BRACKETED, 280.0, 0.3e6, &[act(&c, 1.0, 110e3)]);
        assert_eq!(p, 21e6);
        assert_eq!(s[0].velocity, 0.0);
        assert!(s[0].stalled);
    }

    #[test]
    fn newton_from_a_guess_above_the_root_skips_the_relief_and_finds_the_same_bits() {
        // The order before the relief's check was skipped: the relief first, then
        // Newton from the guess (`root::newton` evaluates the guess itself).
        let reference = |sp: &SupplyParams, guess: f64, speed: f64, acts: &[Actuator; 2]| {
            let SupplyParams::OpenCentre { displacement_m3_per_rad, bypass_coefficient, bypass_closed_at, relief_pa } = *sp else {
                unreachable!()
            };
            let m = meterings(acts, 0.3e6);
            let max_open = acts.iter().fold(0.0f64, |m, a| m.max(a.opening.abs()));
            let k_bypass = bypass_coefficient * (1.0 - max_open / bypass_closed_at).max(0.0).powi(2);
            let q_pump = displacement_m3_per_rad * speed;
            if flow_at(&m, relief_pa) + k_bypass * (relief_pa - 0.3e6).sqrt() - q_pump <= 0.0 {
                return relief_pa;
            }
            root::newton(0.3e6, relief_pa, guess, |p| {
                let (q, slope) = flow_slope_at(&m, p);
                let head = (p - 0.3e6).max(0.0).sqrt();
                (q + k_bypass * head - q_pump, slope + 0.5 * k_bypass / head)
            })
        };
        let c = cyl();
        let sp = open_centre();
        let (mut above, mut below, mut relief) = (0, 0, 0);
        for (o0, o1) in [(1.0, 0.0), (0.3, 0.6), (0.05, -0.2), (1.0, 1.0), (0.0, 0.0)] {
            for (f0, f1) in [(20e3, 5e3), (60e3, -10e3), (104e3, 30e3), (110e3, 110e3)] {
                for speed in [0.0, 120.0, 280.0] {
                    let acts = [act(&c, o0, f0), act(&c, o1, f1)];
                    for guess in [0.0, 0.3e6, 1e6, 5e6, 9e6, 14e6, 20.9e6, 21e6, 30e6, f64::NAN] {
                        let (p, sols) = solve(&sp, Search { method: PressureSolve::Newton, guess_pa: guess }, speed, 0.3e6, &acts);
                        let want = reference(&sp, guess, speed, &acts);
                        assert_eq!(p.to_bits(), want.to_bits(), "openings {o0} {o1} loads {f0} {f1} speed {speed} guess {guess}");
                        let m = meterings(&acts, 0.3e6);
                        assert_eq!(sols, solve_all(&m, want));
                        match p {
                            _ if p == 21e6 => relief += 1,
                            _ if guess > p && guess < 21e6 => above += 1,
                            _ => below += 1,
                        }
                    }
                }
            }
        }
        assert!(above > 50 && below > 50 && relief > 10, "guesses above {above}, below {below}, at the relief {relief}");
    }

    #[test]
    fn closed_centre_holds_pressure_until_flow_limit() {
        let c = cyl();
        let cc = SupplyParams::ClosedCentre { pressure_pa: 25e6, max_displacement_m3_per_rad: 1e-5 };
        let (p, _) = solve(&cc, BRACKETED, 200.0, 0.3e6, &[act(&c, 0.2, 10e3)]);
        assert_eq!(p, 25e6);
        let tiny = SupplyParams::ClosedCentre { pressure_pa: 25e6, max_displacement_m3_per_rad: 1e-7 };
        let (p, s) = solve(&tiny, BRACKETED, 200.0, 0.3e6, &[act(&c, 1.0, 10e3)]);
        assert!(p < 25e6);
        assert!((s[0].supply_flow - 1e-7 * 200.0).abs() < 1e-3 * 2e-5);
    }
}
