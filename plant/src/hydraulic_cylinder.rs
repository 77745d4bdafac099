//! Double-acting hydraulic cylinder: areas, port reliefs, and the quasi-static
//! solution of its velocity, force and chamber pressures under a load.
//!
//! Quasi-static: the oil's compressibility is neglected, so the chamber pressures
//! are those that balance the load at the velocity the metering orifices allow.
//! The hydraulic natural frequencies of these machines (about 5-20 Hz) sit above the
//! controllers' bandwidth (about 1 Hz) and at or above the sensors' rates, so what a
//! controller sees is the quasi-static pressure; the model cannot show pressure
//! ringing. Meter-in and meter-out edges have the same coefficient, in series:
//! `drive = A_in P_s - A_out P_t - (A_in^3 + A_out^3) (v / (k a))^2`.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;

/// Parameters of one cylinder (or of identical cylinders acting in parallel).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderParams {
    /// Number of identical cylinders acting together [-].
    pub count: u32,
    /// Bore diameter [m].
    pub bore_m: f64,
    /// Rod diameter [m].
    pub rod_m: f64,
    /// Stroke from fully retracted (extension 0) to fully extended [m].
    pub stroke_m: f64,
    /// Port relief setting: the highest chamber pressure the load can hold [Pa].
    pub port_relief_pa: f64,
    /// Flow through an open port relief per pascal above its setting [m^3 s^-1 Pa^-1].
    pub relief_flow_gain: f64,
}

impl CylinderParams {
    /// Cap-side area, all cylinders [m^2].
    #[inline]
    pub fn cap_area(&self) -> f64 {
        self.count as f64 * std::f64::consts::PI * 0.25 * self.bore_m * self.bore_m
    }

    /// Rod-side (annulus) area, all cylinders [m^2].
    #[inline]
    pub fn rod_area(&self) -> f64 {
        self.count as f64 * std::f64::consts::PI * 0.25 * (self.bore_m * self.bore_m - self.rod_m * self.rod_m)
    }

    /// Checks ranges; `prefix` is the dotted path of this cylinder.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "count"), self.count as f64, 1.0, 8.0)?;
        check::positive(&check::path(prefix, "bore_m"), self.bore_m, 1.0)?;
        check::positive(&check::path(prefix, "rod_m"), self.rod_m, 1.0)?;
        check::less(&check::path(prefix, "rod_m"), self.rod_m, &check::path(prefix, "bore_m"), self.bore_m)?;
        check::positive(&check::path(prefix, "stroke_m"), self.stroke_m, 5.0)?;
        check::positive(&check::path(prefix, "port_relief_pa"), self.port_relief_pa, 1e8)?;
        check::positive(&check::path(prefix, "relief_flow_gain"), self.relief_flow_gain, 1e-6)?;
        Ok(())
    }
}

/// The load on a cylinder along its axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Load {
    /// External force compressing the cylinder [N]; the force it must push to hold still.
    pub force: f64,
    /// Static (Coulomb) resistance opposing motion in either direction [N].
    pub resistance: f64,
    /// Rate-dependent resistance per unit of rod speed, opposing motion [N s m^-1].
    pub damping: f64,
}

/// The valve opening and supply the cylinder is driven with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Metering opening in [-1, 1]; positive extends.
    pub opening: f64,
    /// Valve orifice coefficient at full opening [m^3 s^-1 Pa^-0.5].
    pub flow_coefficient: f64,
    /// Supply pressure at the valve [Pa].
    pub supply_pa: f64,
    /// Tank (return) pressure [Pa].
    pub tank_pa: f64,
}

/// Quasi-static solution for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Solution {
    /// Rod velocity, positive extending [m/s].
    pub velocity: f64,
    /// Force the cylinder exerts on its load, positive pushing [N].
    pub force: f64,
    /// Cap-side pressure [Pa].
    pub cap_pa: f64,
    /// Rod-side pressure [Pa].
    pub rod_pa: f64,
    /// Flow drawn from the supply [m^3/s].
    pub supply_flow: f64,
    /// True when a port relief is open (the load exceeds what the cylinder can hold).
    pub relieving: bool,
    /// True when the valve is open but the load stops the cylinder.
    pub stalled: bool,
}

impl Solution {
    /// Trapped oil holding a load; beyond the port relief the rest is carried by an
    /// end stop (the relief keeps the chamber from going higher).
    #[inline]
    fn held(cyl: &CylinderParams, force: f64, tank: f64) -> Self {
        let (ac, ar) = (cyl.cap_area(), cyl.rod_area());
        let (cap_pa, rod_pa) = if force >= 0.0 {
            (((force + ar * tank) / ac).min(cyl.port_relief_pa), tank)
        } else {
            (tank, ((ac * tank - force) / ar).min(cyl.port_relief_pa))
        };
        Solution { force: cap_pa * ac - rod_pa * ar, cap_pa, rod_pa, ..Default::default() }
    }
}

/// Solves velocity, force and pressures for a load, a drive, and the current extension.
#[inline]
pub fn solve(cyl: &CylinderParams, drive: &Drive, load: &Load, extension: f64) -> Solution {
    Metering::new(cyl, drive.opening, drive.flow_coefficient, drive.tank_pa, load, extension).solve(drive.supply_pa)
}

/// A cylinder under one opening, load and extension, before the supply pressure is
/// known: what `solve` computes from those alone, kept so that a supply searching
/// for its pressure asks for the flow drawn at each trial pressure at the cost of a
/// square root (`supply_flow`), and solves the cylinder whole once, at the pressure
/// found (`solve`). Both give the bits `solve` gives for the same drive.
#[derive(Debug, Clone, Copy)]
pub struct Metering<'a> {
    cyl: &'a CylinderParams,
    load: Load,
    extension: f64,
    /// Tank pressure [Pa].
    tank: f64,
    /// Direction of the opening: 1 extends, -1 retracts, 0 closed [-].
    d: f64,
    /// Orifice coefficient at this opening [m^3 s^-1 Pa^-0.5].
    k: f64,
    /// Areas of the driven and the draining chamber [m^2].
    a_in: f64,
    a_out: f64,
    /// The draining chamber's force at tank pressure [N].
    back: f64,
    /// The load against the motion, with its static resistance [N].
    opposing: f64,
    /// The rod is at the end stop it is driven towards.
    at_stop: bool,
    /// The orifices' drop per squared rod speed, `(a_in^3 + a_out^3) / k^2` [N s^2 m^-2].
    k2: f64,
}

impl<'a> Metering<'a> {
    /// The cylinder under a metering `opening` in [-1, 1] of a valve with coefficient
    /// `flow_coefficient` [m^3 s^-1 Pa^-0.5], draining to `tank_pa` [Pa].
    #[inline]
    pub fn new(cyl: &'a CylinderParams, opening: f64, flow_coefficient: f64, tank_pa: f64, load: &Load, extension: f64) -> Self {
        let (ac, ar) = (cyl.cap_area(), cyl.rod_area());
        let d = if opening == 0.0 { 0.0 } else { opening.signum() };
        let k = flow_coefficient * opening.abs();
        let (a_in, a_out) = if d > 0.0 { (ac, ar) } else { (ar, ac) };
        Metering {
            cyl,
            load: *load,
            extension,
            tank: tank_pa,
            d,
            k,
            a_in,
            a_out,
            back: a_out * tank_pa,
            opposing: d * load.force + load.resistance,
            at_stop: (d > 0.0 && extension >= cyl.stroke_m) || (d < 0.0 && extension <= 0.0),
            // Cubes as two products: `powi(3)` folded at compile time rounds once, at run
            // time twice, so a constant cylinder would give other bits than one read in.
            k2: (a_in * a_in * a_in + a_out * a_out * a_out) / (k * k),
        }
    }

    /// The force the supply pressure `supply_pa` [Pa] drives the rod with [N].
    #[inline]
    fn available(&self, supply_pa: f64) -> f64 {
        self.a_in * supply_pa - self.back
    }

    /// `sqrt(c^2 + 4 k2 (available - opposing))` [N] when the cylinder moves at
    /// `supply_pa` [Pa] (the rod speed solves `k2 u^2 + c u = available - opposing`);
    /// `None` when closed, stalled or at its stop.
    #[inline]
    fn moving_root(&self, supply_pa: f64) -> Option<f64> {
        let available = self.available(supply_pa);
        let moves = self.d != 0.0 && self.opposing < available && !self.at_stop;
        let c = self.load.damping;
        moves.then(|| (c * c + 4.0 * self.k2 * (available - self.opposing)).sqrt())
    }

    /// Rod speed [m/s] from `moving_root`: the orifice drops and the resistance absorb
    /// the available force.
    #[inline]
    fn speed_of(&self, root: f64) -> f64 {
        (-self.load.damping + root) / (2.0 * self.k2)
    }

    /// Rod speed [m/s] when the cylinder moves at `supply_pa` [Pa]; `None` when
    /// closed, stalled or at its stop.
    #[inline]
    fn speed(&self, supply_pa: f64) -> Option<f64> {
        self.moving_root(supply_pa).map(|root| self.speed_of(root))
    }

    /// Flow drawn from the supply at `supply_pa` [m^3/s]: `solve(supply_pa).supply_flow`.
    #[inline]
    pub fn supply_flow(&self, supply_pa: f64) -> f64 {
        self.speed(supply_pa).map_or(0.0, |u| self.a_in * u)
    }

    /// `supply_flow` at `supply_pa` [m^3/s] and its slope with the supply pressure
    /// [m^3 s^-1 Pa^-1]: `a_in^2 / sqrt(c^2 + 4 k2 (available - opposing))` while the
    /// rod moves (infinite where it starts to, without damping), else zero.
    #[inline]
    pub fn supply_flow_slope(&self, supply_pa: f64) -> (f64, f64) {
        self.moving_root(supply_pa).map_or((0.0, 0.0), |root| (self.a_in * self.speed_of(root), self.a_in * self.a_in / root))
    }

    /// Velocity, force and pressures at the supply pressure `supply_pa` [Pa].
    #[inline]
    pub fn solve(&self, supply_pa: f64) -> Solution {
        let (cyl, load, extension, tank, d, k) = (self.cyl, &self.load, self.extension, self.tank, self.d, self.k);
        let (ac, ar) = (cyl.cap_area(), cyl.rod_area());
        let push_hold = ac * cyl.port_relief_pa - ar * tank;
        let pull_hold = ar * cyl.port_relief_pa - ac * tank;

        let mut sol = if d == 0.0 {
            Solution::held(cyl, load.force, tank)
        } else if let Some(u) = self.speed(supply_pa) {
            let (a_in, a_out) = (self.a_in, self.a_out);
            let p_in = supply_pa - (a_in * u / k).powi(2);
            let p_out = tank + (a_out * u / k).powi(2);
            let (cap_pa, rod_pa) = if d > 0.0 { (p_in, p_out) } else { (p_out, p_in) };
            Solution {
                velocity: d * u,
                force: load.force + d * (load.resistance + load.damping * u),
                cap_pa,
                rod_pa,
                supply_flow: a_in * u,
                relieving: false,
                stalled: false,
            }
        } else if d * load.force <= self.available(supply_pa) + load.resistance {
            // Stalled against resistance or an end stop: the driven chamber sits at supply.
            let (cap_pa, rod_pa) = if d > 0.0 { (supply_pa, tank) } else { (tank, supply_pa) };
            Solution { force: d * self.available(supply_pa), cap_pa, rod_pa, stalled: true, ..Default::default() }
        } else {
            // The load overpowers the drive; the load-holding check valve holds it.
            Solution { stalled: true, ..Solution::held(cyl, load.force, tank) }
        };

        // Port reliefs: a load beyond what the trapped oil can hold drives the rod back.
        let excess_push = load.force - load.resistance - push_hold;
        let excess_pull = -load.force - load.resistance - pull_hold;
        if excess_push > 0.0 && sol.velocity <= 0.0 && extension > 0.0 {
            let flow = cyl.relief_flow_gain * excess_push / ac;
            sol.velocity = sol.velocity.min(-flow / ac);
            sol.force = push_hold;
            sol.cap_pa = cyl.port_relief_pa;
            sol.relieving = true;
        } else if excess_pull > 0.0 && sol.velocity >= 0.0 && extension < cyl.stroke_m {
            let flow = cyl.relief_flow_gain * excess_pull / ar;
            sol.velocity = sol.velocity.max(flow / ar);
            sol.force = -pull_hold;
            sol.rod_pa = cyl.port_relief_pa;
            sol.relieving = true;
        }
        sol
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cyl() -> CylinderParams {
        CylinderParams { count: 1, bore_m: 0.1, rod_m: 0.05, stroke_m: 0.5, port_relief_pa: 25e6, relief_flow_gain: 1e-11 }
    }

    fn drive(opening: f64) -> Drive {
        Drive { opening, flow_coefficient: 5e-7, supply_pa: 20e6, tank_pa: 0.3e6 }
    }

    #[test]
    fn sensed_force_equals_the_load_when_moving_freely() {
        let load = Load { force: 50e3, resistance: 0.0, damping: 0.0 };
        let s = solve(&cyl(), &drive(1.0), &load, 0.2);
        assert!(s.velocity > 0.0);
        let f_sensed = s.cap_pa * cyl().cap_area() - s.rod_pa * cyl().rod_area();
        assert!((f_sensed - 50e3).abs() < 1e-6 * 50e3, "{f_sensed}");
    }

    #[test]
    fn more_load_means_slower() {
        let light = solve(&cyl(), &drive(1.0), &Load { force: 10e3, ..Default::default() }, 0.2);
        let heavy = solve(&cyl(), &drive(1.0), &Load { force: 120e3, ..Default::default() }, 0.2);
        assert!(heavy.velocity < light.velocity && heavy.velocity > 0.0);
    }

    #[test]
    fn impossible_load_stalls_at_supply() {
        let s = solve(&cyl(), &drive(1.0), &Load { force: 0.0, resistance: 1e6, damping: 0.0 }, 0.2);
        assert_eq!(s.velocity, 0.0);
        assert!(s.stalled);
        assert_eq!(s.cap_pa, 20e6);
    }

    #[test]
    fn metered_flow_is_the_whole_solutions_flow_bit_for_bit() {
        // Openings either way and closed (-0.0 too), loads pushing and pulling, with and
        // without resistance and damping, at both stops and between, pressures from
        // below tank to above the relief: the supply's pressure search reads the flow
        // from `supply_flow` and solves whole only at the pressure it finds.
        let c = cyl();
        let mut moving = 0;
        for opening in [-1.0, -0.3, -0.0, 0.0, 1e-9, 0.4, 1.0] {
            for force in [-200e3, -5e3, 0.0, 30e3, 150e3, 400e3] {
                for (resistance, damping) in [(0.0, 0.0), (8e3, 0.0), (2e3, 5e4)] {
                    for extension in [0.0, 0.2, 0.5] {
                        let load = Load { force, resistance, damping };
                        let m = Metering::new(&c, opening, 5e-7, 0.3e6, &load, extension);
                        for supply_pa in [0.1e6, 0.3e6, 2e6, 11.7e6, 20e6, 26e6] {
                            let whole = solve(&c, &Drive { supply_pa, ..drive(opening) }, &load, extension);
                            assert_eq!(m.solve(supply_pa), whole);
                            assert_eq!(
                                m.supply_flow(supply_pa).to_bits(),
                                whole.supply_flow.to_bits(),
                                "{opening} {force} {extension} {supply_pa}"
                            );
                            moving += usize::from(whole.supply_flow > 0.0);
                        }
                    }
                }
            }
        }
        assert!(moving > 100, "the grid moves the rod ({moving} cases)");
    }

    #[test]
    fn the_flows_slope_is_its_derivative() {
        let c = cyl();
        for (opening, force, damping) in [(1.0, 30e3, 0.0), (-0.4, -5e3, 5e4), (0.3, 100e3, 2e4)] {
            let load = Load { force, resistance: 2e3, damping };
            let m = Metering::new(&c, opening, 5e-7, 0.3e6, &load, 0.2);
            for p in [18e6, 20e6, 24e6] {
                let (q, slope) = m.supply_flow_slope(p);
                assert_eq!(q.to_bits(), m.supply_flow(p).to_bits());
                let numeric = (m.supply_flow(p + 10.0) - m.supply_flow(p - 10.0)) / 20.0;
                assert!(q > 0.0 && (slope - numeric).abs() < 1e-6 * numeric, "{opening} {force} {p}: {slope} against {numeric}");
            }
        }
        let held = Metering::new(&c, 0.0, 5e-7, 0.3e6, &Load::default(), 0.2);
        assert_eq!(held.supply_flow_slope(20e6), (0.0, 0.0));
    }
}
