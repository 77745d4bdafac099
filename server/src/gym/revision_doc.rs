//! The revision table rendered as the Version History (`docs/revisions.md`,
//! `loader-gym revisions`): one section per revision with what changed and every
//! family's knobs, so the document cannot drift from the table it shows.

use loader_gym_plant::{PileModel, PressureSolve};

use crate::gym::revision::{Knobs, LATEST_REVISION, REVISIONS};

const FAMILIES: [(&str, PileModel); 6] = [
    ("r520s", PileModel::Reduced),
    ("r520s", PileModel::Rocks),
    ("r520s", PileModel::Multiscale),
    ("st14", PileModel::Reduced),
    ("st14", PileModel::Rocks),
    ("st14", PileModel::Multiscale),
];

fn row(machine: &str, pile: PileModel, k: &Knobs) -> String {
    let dt = k.physics_step_s.map_or("machine's own".to_string(), |dt| format!("{} ms", dt * 1e3));
    let dig = k.alc_dig_timeout_s.map_or("policy's own".to_string(), |t| format!("{t} s"));
    let solve = match k.pressure_solve {
        PressureSolve::Bracketed => "bracketed",
        PressureSolve::Newton => "newton",
    };
    format!(
        "| {machine} | {} | {} | {} | {} s | {dig} | {} | {solve} | {dt} |",
        pile.name(),
        if k.scaled_observations { "scaled" } else { "raw" },
        if k.payload_reward_as_captured { "as captured" } else { "at the end" },
        k.alc_pose_timeout_s,
        k.free_air_steps,
    )
}

/// The Version History as Markdown, newest revision first.
pub fn revisions_markdown() -> String {
    let mut out = String::from(
        "# Env revisions\n\n\
         Generated from the revision table (`server/src/gym/revision.rs`) by `loader-gym revisions`;\n\
         `tests/revisions.rs` checks this file against it. An env follows one revision: the\n\
         gymnasium ids' version (`LoaderGym/ST14-Dig-v6`), `EnvConfig.revision` and\n\
         `EvaluateRequest.revision` over gRPC (0, the default, for the latest), the `revision`\n\
         setting of dm_env_rpc and `--revision` on the command line. A published revision never\n\
         changes: its trajectories are pinned. Knobs set over a revision (`RevisionOverrides`,\n\
         Python keywords of the same names) make an env that is no published revision; its\n\
         spec lists them.\n\n",
    );
    out += &format!("The latest revision is {LATEST_REVISION}.\n");
    for r in REVISIONS.iter().rev() {
        out += &format!("\n## Revision {}\n\n{}\n\n", r.number, r.changes);
        out += "| machine | pile model | observations | payload reward | ALC pose timeout | ALC dig timeout | free-air steps | pressure search | physics step |\n";
        out += "|---|---|---|---|---|---|---|---|---|\n";
        for (m, p) in FAMILIES {
            out += &row(m, p, &r.knobs_for(m, p));
            out.push('\n');
        }
    }
    out += "\nThe piles with bodies (rocks, multiscale) step every physics step whatever the free-air\n\
             steps; the reduced pile alone takes another physics step. Before revision 1 there\n\
             was a first plant (v0), retired: the fidelity round replaced it.\n";
    out
}
