//! The README's results table is not typed by hand: each row names the committed evaluation JSON
//! (schema `haic.eval/2`, `haic eval --json`) it comes from in its last column, and this test
//! formats every other cell but the label from that file and fails when the README differs.
//! `HAIC_WRITE_DOCS=1 cargo test --release -p haic --test readme_results` rewrites the cells.
//! It also holds the table to the current protocol: randomized physics, 64 episodes.

use serde_json::Value;
use std::path::{Path, PathBuf};

const BEGIN: &str = "<!-- results:begin";
const END: &str = "<!-- results:end -->";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `[name](path)` → `path`.
fn link_target(cell: &str) -> Option<&str> {
    let start = cell.find("](")? + 2;
    let end = start + cell[start..].find(')')?;
    Some(&cell[start..end])
}

fn num(v: &Value, key: &str, file: &Path) -> f64 {
    v.get(key)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("{}: no number `{key}`", file.display()))
}

/// The cells a row shows for one evaluation: iteration, SR, mean length, endings, E_mpbpe and
/// E_mpope (mean ± std, mm), in the README's column order.
fn cells_of(json: &Value, file: &Path) -> Vec<String> {
    assert_eq!(
        json["schema"],
        "haic.eval/2",
        "{}: not the table protocol's schema",
        file.display()
    );
    assert_eq!(
        json["physics"],
        "randomized",
        "{}: the table protocol is randomized",
        file.display()
    );
    assert_eq!(
        json["episodes"],
        64,
        "{}: the table protocol runs 64 episodes",
        file.display()
    );
    assert_eq!(
        json["start_frame"],
        0,
        "{}: episodes start at frame 0",
        file.display()
    );
    let iteration = json["iteration"].as_u64().expect("iteration");
    let mut endings: Vec<(String, u64)> = json["endings"]
        .as_object()
        .expect("endings")
        .iter()
        .map(|(k, v)| (k.replace('_', " "), v.as_u64().expect("ending count")))
        .collect();
    endings.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let endings: Vec<String> = endings.iter().map(|(k, n)| format!("{k} {n}")).collect();
    let metric = |name: &str| {
        let m = &json["metrics"][name];
        assert_eq!(m["unit"], "mm", "{}: {name} in mm", file.display());
        format!("{:.1} ± {:.1}", num(m, "mean", file), num(m, "std", file))
    };
    vec![
        if iteration == 0 {
            "–".to_string()
        } else {
            iteration.to_string()
        },
        format!("{:.0} %", 100.0 * num(json, "success_rate", file)),
        format!("{:.1}", num(json, "mean_episode_length", file)),
        endings.join(", "),
        metric("E_mpbpe"),
        metric("E_mpope"),
    ]
}

#[test]
fn the_readme_results_table_is_its_json_files() {
    let readme_path = root().join("README.md");
    let readme = std::fs::read_to_string(&readme_path).expect("README.md");
    let begin = readme
        .find(BEGIN)
        .expect("README.md has a results table marker");
    let body_start = begin + readme[begin..].find('\n').expect("marker line") + 1;
    let body_end = body_start
        + readme[body_start..]
            .find(END)
            .expect("the table's end marker");
    let mut rows = 0;
    let mut out = Vec::new();
    let mut mismatches = Vec::new();
    for line in readme[body_start..body_end].lines() {
        let cells: Vec<&str> = line.split('|').collect();
        // | policy | 6 generated cells | JSON |  → 8 cells plus the empty ends.
        let is_row = cells.len() == 10 && line.starts_with('|') && !line.starts_with("|---");
        let target = if is_row { link_target(cells[8]) } else { None };
        let Some(target) = target else {
            out.push(line.to_string());
            continue;
        };
        rows += 1;
        let file = root().join(target);
        let text = std::fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("README.md names {target}, which cannot be read: {e}"));
        let json: Value = serde_json::from_str(&text).expect("eval JSON");
        let want = cells_of(&json, &file);
        let have: Vec<String> = cells[2..8].iter().map(|c| c.trim().to_string()).collect();
        if have != want {
            mismatches.push(format!(
                "{}\n  README: {have:?}\n  {target}: {want:?}",
                cells[1].trim()
            ));
        }
        out.push(format!(
            "| {} | {} | {} |",
            cells[1].trim(),
            want.join(" | "),
            cells[8].trim()
        ));
    }
    assert!(
        rows >= 4,
        "the results table has {rows} rows naming a JSON file"
    );
    if mismatches.is_empty() {
        return;
    }
    if std::env::var_os("HAIC_WRITE_DOCS").is_some() {
        let mut table = out.join("\n");
        table.push('\n');
        let new = format!("{}{}{}", &readme[..body_start], table, &readme[body_end..]);
        std::fs::write(&readme_path, new).expect("write README.md");
        eprintln!(
            "rewrote {} row(s) of README.md's results table",
            mismatches.len()
        );
        return;
    }
    panic!(
        "README.md's results table differs from the JSON files it names:\n{}\n\
         Regenerate the cells with: HAIC_WRITE_DOCS=1 cargo test --release -p haic --test readme_results",
        mismatches.join("\n")
    );
}
