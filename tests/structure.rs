//! The architecture's mechanical invariants, checked on the source tree: no file
//! under a crate's `src/` over 450 lines, no module import cycle inside any crate,
//! the server crate free of the command line's and the report's dependencies, and
//! the controllers crate holding no plant.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const CRATES: [&str; 9] = ["params", "spheres", "plant", "controllers", "episode", "render", "report", "server", "."];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// A crate's modules by path (`""` for the root, `"gym::env"`) with their source.
fn modules(krate: &str) -> BTreeMap<String, String> {
    let src = root().join(krate).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .into_iter()
        .map(|f| {
            let rel = f.strip_prefix(&src).unwrap().with_extension("");
            let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
            if matches!(parts.last().map(String::as_str), Some("lib" | "main" | "mod")) {
                parts.pop();
            }
            (parts.join("::"), std::fs::read_to_string(&f).unwrap())
        })
        .collect()
}

/// The paths a `use` declaration names, braces expanded (`a::{b, c::d}` -> `a::b`, `a::c::d`).
fn expand(prefix: &str, tree: &str, out: &mut Vec<String>) {
    let Some(open) = tree.find('{') else {
        out.push(format!("{prefix}{tree}"));
        return;
    };
    let (head, inner) = (&tree[..open], &tree[open + 1..tree.rfind('}').unwrap()]);
    let (mut depth, mut start) = (0, 0);
    for (i, c) in inner.char_indices().chain(std::iter::once((inner.len(), ','))) {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                let part = inner[start..i].trim();
                if !part.is_empty() {
                    expand(&format!("{prefix}{head}"), part, out);
                }
                start = i + 1;
            }
            _ => {}
        }
    }
}

fn uses(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("use ") {
        let line_start = rest[..i].rfind('\n').map_or(0, |n| n + 1);
        let before = rest[line_start..i].trim();
        let end = rest[i..].find(';').map_or(rest.len(), |e| i + e);
        if before.is_empty() || before == "pub" || before == "pub(crate)" {
            let tree: String = rest[i + 4..end].chars().filter(|c| !c.is_whitespace()).collect();
            expand("", &tree, &mut out);
        }
        rest = &rest[end.min(rest.len() - 1) + 1..];
    }
    out
}

/// Module -> the sibling or outer modules it imports from (imports of a module's
/// own children are its `mod` declarations, not dependencies).
fn import_graph(krate: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules(krate);
    let names: BTreeSet<String> = mods.keys().cloned().collect();
    let mut graph = BTreeMap::new();
    for (m, text) in &mods {
        let mut deps = BTreeSet::new();
        let here: Vec<&str> = if m.is_empty() { vec![] } else { m.split("::").collect() };
        for u in uses(text) {
            let segs: Vec<&str> = u.split(" as ").next().unwrap().split("::").collect();
            let mut full: Vec<&str> = match segs[0] {
                "crate" => vec![],
                "super" => here[..here.len().saturating_sub(1)].to_vec(),
                "self" => here.clone(),
                _ => continue,
            };
            full.extend(segs[1..].iter().filter(|s| **s != "super"));
            if let Some(target) = (0..=full.len()).rev().map(|k| full[..k].join("::")).find(|c| names.contains(c))
                && target != *m
                && !target.starts_with(&format!("{m}::"))
                && !m.is_empty()
            {
                deps.insert(target);
            }
        }
        graph.insert(m.clone(), deps);
    }
    graph
}

fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        u: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(u.to_string(), 1);
        stack.push(u.to_string());
        for v in &g[u] {
            match state.get(v.as_str()) {
                Some(1) => {
                    let i = stack.iter().position(|s| s == v).unwrap();
                    return Some(stack[i..].iter().cloned().chain([v.clone()]).collect());
                }
                None => {
                    if let Some(c) = visit(v, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(u.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in graph.keys() {
        if !state.contains_key(m)
            && let Some(c) = visit(m, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn no_source_file_is_over_450_lines() {
    for krate in CRATES {
        let mut files = Vec::new();
        rust_files(&root().join(krate).join("src"), &mut files);
        for f in files {
            let n = std::fs::read_to_string(&f).unwrap().lines().count();
            assert!(n <= 450, "{} has {n} lines", f.display());
        }
    }
}

#[test]
fn no_crate_has_a_module_import_cycle() {
    for krate in CRATES {
        let graph = import_graph(krate);
        assert!(graph.len() > 1 || krate == ".", "{krate}: modules not found");
        assert_eq!(find_cycle(&graph), None, "{krate}: import cycle");
    }
    // The checker finds a cycle when there is one.
    let mut g = BTreeMap::new();
    g.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    g.insert("b".to_string(), BTreeSet::from(["a".to_string()]));
    assert!(find_cycle(&g).is_some());
}

#[test]
fn the_server_crate_is_the_grpc_library_only() {
    let manifest = std::fs::read_to_string(root().join("server/Cargo.toml")).unwrap();
    let deps = manifest.split("[dependencies]").nth(1).unwrap().split("\n[").next().unwrap();
    for forbidden in ["loader-gym-report", "clap", "anyhow", "tracing-subscriber", "plotters", "toml"] {
        assert!(!deps.lines().any(|l| l.trim_start().starts_with(forbidden)), "server depends on {forbidden}");
    }
}

#[test]
fn the_render_crate_knows_no_network_and_the_plant_no_pictures() {
    let deps = |krate: &str| {
        let manifest = std::fs::read_to_string(root().join(krate).join("Cargo.toml")).unwrap();
        manifest.split("[dependencies]").nth(1).unwrap().split("\n[").next().unwrap().to_string()
    };
    for forbidden in ["tonic", "prost", "tokio", "loader-gym-server", "loader-gym-report"] {
        assert!(!deps("render").lines().any(|l| l.trim_start().starts_with(forbidden)), "render depends on {forbidden}");
    }
    for forbidden in ["loader-gym-render", "gif", "loader-gym-controllers", "loader-gym-episode"] {
        assert!(!deps("plant").lines().any(|l| l.trim_start().starts_with(forbidden)), "plant depends on {forbidden}");
    }
}

#[test]
fn the_sphere_solver_and_the_parameter_checks_stand_alone() {
    let deps = |krate: &str| {
        let manifest = std::fs::read_to_string(root().join(krate).join("Cargo.toml")).unwrap();
        manifest.split("[dependencies]").nth(1).unwrap().split("\n[").next().unwrap().to_string()
    };
    let names = |d: String| {
        d.lines().filter_map(|l| l.split(['.', ' ', '=']).next()).filter(|n| !n.is_empty()).map(str::to_string).collect::<Vec<_>>()
    };
    assert_eq!(names(deps("spheres")), ["loader-gym-params", "nalgebra", "serde"]);
    assert_eq!(names(deps("params")), ["thiserror"]);
}

#[test]
fn the_controllers_never_hold_a_plant() {
    for (m, text) in modules("controllers") {
        let code: String = text.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n");
        let holds = code.split(|c: char| !c.is_alphanumeric() && c != '_').any(|w| w == "Plant" || w == "Truth");
        assert!(!holds, "controllers::{m} names Plant or Truth");
    }
}

/// Whether a line names an env id or a revision: an id's version (`-v6`, "the v5
/// ids"), an id itself, or a revision number. Those belong to the server's gym layer.
fn names_an_id_version(line: &str) -> bool {
    let l = line.to_lowercase();
    let words: Vec<&str> = l.split(|c: char| !c.is_alphanumeric() && c != '-').filter(|w| !w.is_empty()).collect();
    let version = |w: &str| w.len() > 1 && w.starts_with('v') && w[1..].chars().all(|c| c.is_ascii_digit());
    l.contains("loadergym/")
        || words.iter().any(|w| w.rsplit_once("-v").is_some_and(|(_, n)| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit())))
        || words.windows(2).any(|p| version(p[0]) && (p[1] == "ids" || p[1] == "id"))
        || words.windows(2).any(|p| (p[0] == "env" && (p[1] == "ids" || p[1] == "id")) || (p[0] == "the" && p[1] == "ids"))
        || words.windows(2).any(|p| p[0] == "revision" && p[1].chars().all(|c| c.is_ascii_digit()))
}

#[test]
fn no_crate_below_the_gym_layer_names_an_env_id_or_revision() {
    assert!(names_an_id_version("the R520S's -v6 ids ask for 4 ms"));
    assert!(names_an_id_version("LoaderGym/ST14-Dig-v2"));
    assert!(names_an_id_version("at 15 s (the v2 ids)"));
    assert!(names_an_id_version("as revision 5 does"));
    assert!(!names_an_id_version("soft-step sequential impulses (Box2D v3)"));
    assert!(!names_an_id_version("Evaluation protocol v1: which seeds"));
    assert!(!names_an_id_version("allowed the id of a box"));
    for krate in ["params", "spheres", "plant", "controllers", "episode", "report", "render"] {
        let mut files = Vec::new();
        for dir in ["src", "tests", "benches", "examples"] {
            let d = root().join(krate).join(dir);
            if d.is_dir() {
                rust_files(&d, &mut files);
            }
        }
        for f in files {
            for (n, line) in std::fs::read_to_string(&f).unwrap().lines().enumerate() {
                assert!(!names_an_id_version(line), "{}:{}: names an env id or revision: {line}", f.display(), n + 1);
            }
        }
    }
}

#[test]
fn no_module_comment_is_over_25_lines() {
    for krate in CRATES {
        let mut files = Vec::new();
        rust_files(&root().join(krate).join("src"), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let n = text.lines().take_while(|l| l.starts_with("//!")).count();
            assert!(n <= 25, "{} opens with a {n}-line module comment; say what it is and why in a few lines", f.display());
        }
    }
}
