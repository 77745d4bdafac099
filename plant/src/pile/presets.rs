//! The three piles of the field study. Rock density and fragment size are the
//! paper's (water displacement; mean +- 1 sd); geometry and resistance factors are
//! estimates, tuned so that the machines' thrust stalls at a plausible penetration
//! and the ALC's reported force levels appear (see the parameter notes below).

use super::{FloorParams, PileParams};

/// Names of the pile presets, in the order the brief lists them.
pub const PILE_PRESETS: [&str; 3] = ["queens_limestone", "drift159_limestone", "drift165_granite"];

/// Asphalt outdoors. Estimates: rubber on dry asphalt peaks near 0.75 and slides near
/// 0.6; rolling resistance 0.02 on hard pavement; stiffness is the small loader's
/// front tyres' vertical stiffness (the floor itself is far stiffer).
fn asphalt() -> FloorParams {
    FloorParams {
        tyre_friction_peak: 0.75,
        tyre_friction_slide: 0.6,
        rolling_resistance: 0.02,
        stiffness_n_per_m: 2.0e6,
        steel_friction: 0.5,
    }
}

/// Gravel and clay over rock, underground. Estimates: mine roads give 0.6 peak and
/// 0.5 sliding friction, rolling resistance about 0.04; stiffness is the LHD's front
/// tyres' vertical stiffness.
fn mine_floor() -> FloorParams {
    FloorParams {
        tyre_friction_peak: 0.6,
        tyre_friction_slide: 0.5,
        rolling_resistance: 0.04,
        stiffness_n_per_m: 1.0e7,
        steel_friction: 0.5,
    }
}

/// A pile preset by name, or `None`.
pub fn pile_preset(name: &str) -> Option<PileParams> {
    match name {
        // Density and size: paper. Height and face angle: estimate for a pile a
        // 1-tonne loader digs (about 1.5 m, angle of repose of blasted rock 37 deg).
        "queens_limestone" => Some(PileParams {
            name: name.into(),
            rock_density_kg_m3: 2650.0,
            rock_density_sd_kg_m3: 1120.0,
            fragment_size_m: 0.063,
            fragment_size_sd_m: 0.039,
            porosity: 0.35,
            height_m: 1.5,
            face_angle_rad: 37f64.to_radians(),
            penetration_factor: 2.2,
            curl_factor: 0.8,
            cohesion_pa: 1000.0,
            cohesion_log_sd: 0.15,
            rate_reference_mps: 0.3,
            // Estimate: granular material mobilises its strength over a few
            // percent strain of the sheared layer, a few centimetres of lip travel.
            curl_mobilisation_m: 0.03,
            tool_friction: 0.3,
            core_stiffening_per_m: 0.3,
            fill_efficiency: 0.8,
            settled_probability: 0.5,
            settled_factor: 1.25,
            unsettled_density_factor: 0.93,
            fluctuation_log_sd: 0.15,
            oversize_mean_count: 1.0,
            oversize_force_factor: 1.5,
            floor: asphalt(),
        }),
        // Density and size: paper. Geometry: estimate for a drift-face muck pile
        // (3 m, 38 deg). Coarser than the outdoor pile: larger fluctuation.
        "drift159_limestone" => Some(PileParams {
            name: name.into(),
            rock_density_kg_m3: 2720.0,
            rock_density_sd_kg_m3: 600.0,
            fragment_size_m: 0.20,
            fragment_size_sd_m: 0.09,
            porosity: 0.3,
            height_m: 3.0,
            face_angle_rad: 38f64.to_radians(),
            penetration_factor: 2.2,
            curl_factor: 0.8,
            cohesion_pa: 1500.0,
            cohesion_log_sd: 0.15,
            rate_reference_mps: 0.3,
            // Estimate: granular material mobilises its strength over a few
            // percent strain of the sheared layer, a few centimetres of lip travel.
            curl_mobilisation_m: 0.03,
            tool_friction: 0.3,
            core_stiffening_per_m: 0.3,
            fill_efficiency: 0.8,
            settled_probability: 0.5,
            settled_factor: 1.25,
            unsettled_density_factor: 0.93,
            fluctuation_log_sd: 0.25,
            oversize_mean_count: 1.5,
            oversize_force_factor: 1.5,
            floor: mine_floor(),
        }),
        // Density and size: paper (over 200 t of imported blasted granite). Geometry:
        // estimate (3.5 m, 40 deg). Coarsest pile: largest fluctuation, most oversize.
        "drift165_granite" => Some(PileParams {
            name: name.into(),
            rock_density_kg_m3: 2470.0,
            rock_density_sd_kg_m3: 1280.0,
            fragment_size_m: 0.48,
            fragment_size_sd_m: 0.19,
            porosity: 0.3,
            height_m: 3.5,
            face_angle_rad: 40f64.to_radians(),
            penetration_factor: 2.2,
            curl_factor: 0.8,
            cohesion_pa: 800.0,
            cohesion_log_sd: 0.15,
            rate_reference_mps: 0.3,
            // Estimate: granular material mobilises its strength over a few
            // percent strain of the sheared layer, a few centimetres of lip travel.
            curl_mobilisation_m: 0.03,
            tool_friction: 0.3,
            core_stiffening_per_m: 0.3,
            fill_efficiency: 0.8,
            settled_probability: 0.5,
            settled_factor: 1.25,
            unsettled_density_factor: 0.93,
            fluctuation_log_sd: 0.35,
            oversize_mean_count: 2.0,
            oversize_force_factor: 1.5,
            floor: mine_floor(),
        }),
        _ => None,
    }
}
