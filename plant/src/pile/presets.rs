//! The three piles of the field study. Fragment size and the density spread are the
//! paper's (water displacement; mean +- 1 sd); the drift piles' mean densities are
//! textbook values (the paper's sample means cannot order them; see the notes);
//! geometry and resistance factors are estimates, tuned so that the machines' thrust
//! stalls at a plausible penetration and the ALC's reported force levels appear (see
//! the parameter notes below).

use super::{FloorParams, Intake, JamParams, PileParams};

/// Names of the pile presets, in the order the brief lists them.
pub const PILE_PRESETS: [&str; 3] = ["queens_limestone", "drift159_limestone", "drift165_granite"];

/// Asphalt outdoors. Estimates: rubber on dry asphalt peaks near 0.75 and slides near
/// 0.6; rolling resistance 0.02 on hard pavement; stiffness is the small loader's
/// front tyres' vertical stiffness (the floor itself is far stiffer); height varying
/// by 1 cm over a metre (patches, ruts, fines left by earlier digs); stiffness barely
/// varying.
fn asphalt() -> FloorParams {
    FloorParams {
        tyre_friction_peak: 0.75,
        tyre_friction_slide: 0.6,
        rolling_resistance: 0.02,
        stiffness_n_per_m: 2.0e6,
        steel_friction: 0.5,
        roughness_sd_m: 0.01,
        roughness_length_m: 1.0,
        stiffness_log_sd: 0.1,
    }
}

/// Gravel and clay over rock, underground. Estimates: mine roads give 0.6 peak and
/// 0.5 sliding friction, rolling resistance about 0.04; stiffness is the LHD's front
/// tyres' vertical stiffness; height varying by 2 cm over 2 m (a graded drift floor
/// with potholes and ridges); softness from clay to rock (log sd 0.5).
fn mine_floor() -> FloorParams {
    FloorParams {
        tyre_friction_peak: 0.6,
        tyre_friction_slide: 0.5,
        rolling_resistance: 0.04,
        stiffness_n_per_m: 1.0e7,
        steel_friction: 0.5,
        roughness_sd_m: 0.02,
        roughness_length_m: 2.0,
        stiffness_log_sd: 0.5,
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
            // Fitted to the field's R520S digs: with 0.8 the PI ALC curled through the
            // pile in 2.9 s (field 9.6 +- 3.8 s) doing 8.7 kJ of work (field 27-32 kJ);
            // 2.0 gives 5.4 s and 18 kJ while the boom force stays below Case 2's
            // 178 kN target (the curl reaction loads the boom through the lip, and
            // more makes the PI hover at its target and stall, which the field's
            // tuned PI did not).
            curl_factor: 2.0,
            cohesion_pa: 1000.0,
            // Estimate: an outdoor pile wetted by rain and dried by sun from one field
            // day to the next (fines and moisture raise cohesion and stiffness): the
            // stiffness varies about 1.5x either way (log sd 0.4), which is what
            // spreads saturated digging's payload as in the field (784 +- 254 kg)
            // while the PI, which waits for the force, still fills its bucket.
            cohesion_log_sd: 0.4,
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
            // Estimates: the toe 15 cm either way of where the machine is aimed, the
            // face 3 deg either way of its repose angle; fragments rolled off the
            // face lie 2 cm deep at the toe on average, thinning over 0.4 m; gravelly
            // spill carries 300 kPa under the bucket; a loose blasted-rock pile's
            // modulus about 5 MPa.
            // Estimate: the thrust confines the material the bucket curls through; 0.3
            // of the penetration force at the lip, a share of the rock-on-steel
            // friction the thrust presses on the bucket's floor.
            curl_confinement: 0.3,
            toe_sd_m: 0.15,
            face_angle_sd_rad: 3f64.to_radians(),
            spill_mean_m: 0.02,
            spill_length_m: 0.4,
            spill_bearing_pa: 3e5,
            elastic_modulus_pa: 5e6,
            intake: Intake::LipArc,
            jam: None,
            floor: asphalt(),
        }),
        // Size and density spread: paper. Mean density: textbook compact limestone
        // (2.5-2.7 t/m3), not the paper's 2720 +- 600 kg/m3 sample mean, whose
        // standard error (hundreds of kg/m3 from a handful of water-displacement
        // samples) cannot order the two drift piles; the study itself found the
        // granite the denser rock, and textbook densities agree (see granite).
        // Geometry: estimate for a drift-face muck pile (3 m, 38 deg). Coarser than
        // the outdoor pile: larger fluctuation.
        "drift159_limestone" => Some(PileParams {
            name: name.into(),
            rock_density_kg_m3: 2600.0,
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
            // Estimates: the toe 30 cm either way, the face 3 deg either way; spill
            // 2 cm deep at the toe on average, thinning over 1 m, loose fragments
            // on the drift floor bearing 100 kPa before the bucket pushes them
            // aside (a 40 t LHD bulldozes what would lift a small loader's bucket);
            // a drift muck pile's modulus about 10 MPa.
            curl_confinement: 0.0,
            toe_sd_m: 0.3,
            face_angle_sd_rad: 3f64.to_radians(),
            spill_mean_m: 0.02,
            spill_length_m: 1.0,
            spill_bearing_pa: 1e5,
            elastic_modulus_pa: 1e7,
            intake: Intake::LipArc,
            jam: None,
            floor: mine_floor(),
        }),
        // Size and density spread: paper (over 200 t of imported blasted granite).
        // Mean density: textbook granite (2.65-2.75 t/m3), not the paper's 2470 +-
        // 1280 kg/m3 sample mean (standard error several hundred kg/m3); with the
        // sample means limestone would load more, against the study's finding
        // that the denser granite loaded more. Geometry: estimate (3.5 m, 40 deg).
        // Coarsest pile: largest fluctuation, most oversize.
        "drift165_granite" => Some(PileParams {
            name: name.into(),
            rock_density_kg_m3: 2700.0,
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
            // Estimates: the toe 30 cm either way, the face 3 deg either way; spill
            // 2 cm deep at the toe on average, thinning over 1 m, loose fragments
            // on the drift floor bearing 100 kPa before the bucket pushes them
            // aside (a 40 t LHD bulldozes what would lift a small loader's bucket);
            // a drift muck pile's modulus about 10 MPa.
            curl_confinement: 0.0,
            toe_sd_m: 0.3,
            face_angle_sd_rad: 3f64.to_radians(),
            spill_mean_m: 0.02,
            spill_length_m: 1.0,
            spill_bearing_pa: 1e5,
            elastic_modulus_pa: 1e7,
            intake: Intake::LipArc,
            jam: None,
            floor: mine_floor(),
        }),
        _ => None,
    }
}

/// The fragment jams of a pile preset (`PileParams::jam`), for the causal dig that
/// no published revision uses yet; `None` for an unknown name. Estimates: the
/// point-load index from ISRM (1985)'s typical ranges (limestone 1-8 MPa: 4 MPa;
/// granite 5-15 MPa: 8 MPa); one jam per 16 mean fragment sizes of lip path; a
/// strength spread of log sd 0.5 (fragment shape, contact, how many share the
/// chain); static fatigue over 4 s (rock held near its strength fails in seconds);
/// cleared after one fragment size of curl.
pub fn jam_preset(name: &str) -> Option<JamParams> {
    let (fragment_m, index_pa) = match name {
        "queens_limestone" => (0.063, 4e6),
        "drift159_limestone" => (0.20, 4e6),
        "drift165_granite" => (0.48, 8e6),
        _ => return None,
    };
    Some(JamParams {
        spacing_m: 16.0 * fragment_m,
        point_load_index_pa: index_pa,
        strength_log_sd: 0.5,
        creep_time_s: 4.0,
        release_sizes: 1.0,
    })
}
