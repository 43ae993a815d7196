//! The layers of the crate run one way (docs/ARCHITECTURE.md): no module imports one of a
//! higher layer, and the top-level modules import each other without a circle. Read from the
//! sources: every `crate::module` outside comments and test modules is an import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Bottom to top; modules of one layer may import each other (without a circle).
const LAYERS: &[&[&str]] = &[
    &["core"],
    &["state"],
    &["laws"],
    &["neighbour"],
    &["scene"],
    &["integrate", "system"],
    &["de", "fe"],
    &["coupling", "contact"],
    &["model", "pipeline", "simulation"],
    &["io", "parallel"],
    &["suite"],
    &["python", "bin", "lib"],
];

fn layer(m: &str) -> usize {
    LAYERS
        .iter()
        .position(|l| l.contains(&m))
        .unwrap_or_else(|| panic!("module {m} is in no layer of tests/layers.rs"))
}

/// Top-level module of a file under src/.
fn module_of(rel: &Path) -> String {
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy()
        .to_string();
    first.trim_end_matches(".rs").to_string()
}

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The crate modules a source file imports (code only: comments and `#[cfg(test)]` modules
/// left out).
fn imports(text: &str) -> BTreeSet<String> {
    let code = text.split("#[cfg(test)]\nmod tests").next().unwrap();
    let mut out = BTreeSet::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap();
        for (k, _) in line.match_indices("crate::") {
            let after = &line[k + 7..];
            // `crate::{a::x, b}` names several
            let heads: Vec<&str> = match after.strip_prefix('{') {
                Some(group) => group.split(',').collect(),
                None => vec![after],
            };
            for h in heads {
                let name: String = h
                    .trim_start()
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if name.chars().next().is_some_and(|c| c.is_ascii_lowercase()) {
                    out.insert(name);
                }
            }
        }
    }
    out
}

#[test]
fn layers_run_one_way_and_modules_import_without_a_circle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut upward = Vec::new();
    for f in &files {
        let from = module_of(f.strip_prefix(&src).unwrap());
        let text = std::fs::read_to_string(f).unwrap();
        for to in imports(&text) {
            if to == from {
                continue;
            }
            if layer(&to) > layer(&from) {
                upward.push(format!("{} imports crate::{to}", f.display()));
            }
            graph.entry(from.clone()).or_default().insert(to);
        }
    }
    assert!(
        upward.is_empty(),
        "imports of a higher layer:\n{}",
        upward.join("\n")
    );
    // no circle: repeatedly remove modules that import nothing left
    let mut left = graph.clone();
    loop {
        let done: Vec<String> = left
            .iter()
            .filter(|(_, to)| to.iter().all(|t| !left.contains_key(t)))
            .map(|(m, _)| m.clone())
            .collect();
        if done.is_empty() {
            break;
        }
        for m in done {
            left.remove(&m);
        }
    }
    assert!(
        left.is_empty(),
        "modules importing each other in a circle: {left:?}"
    );
    // the layers hold every module (a new one must be placed)
    for m in graph.keys() {
        layer(m);
    }
}

#[test]
fn the_check_sees_an_upward_import() {
    let text = "use crate::model::Model;\nuse crate::{de::X, io};\n// crate::parallel in a comment\n#[cfg(test)]\nmod tests {\n use crate::pipeline;\n}\n";
    let want = ["de", "io", "model"].map(String::from);
    assert_eq!(imports(text), BTreeSet::from(want));
    assert!(layer("model") > layer("de"));
}
