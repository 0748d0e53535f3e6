//! The settings' reference: every setting's path, doc, unit, default and
//! choices, read from the JSON schema that the fields' doc comments make
//! (schemars), so that the docs cannot drift from the code.

use std::fmt::Write as _;

use serde_json::Value as Json;

use super::{tree, Settings};

/// One setting, documented.
#[derive(Clone, Debug, PartialEq)]
pub struct SettingDoc {
    /// Its path (`whole_body.toe_off_rad`).
    pub path: String,
    /// Its doc comment, on one line.
    pub doc: String,
    /// Its unit from its name's suffix (see [`unit_of`]); empty when the
    /// name has none (its doc says it).
    pub unit: &'static str,
    /// Its default, in TOML.
    pub default: String,
    /// The names it takes, for a choice.
    pub choices: Vec<String>,
}

/// A group of settings (a TOML table) and its doc.
#[derive(Clone, Debug, PartialEq)]
struct GroupDoc {
    path: String,
    doc: String,
}

/// The unit that a setting's name ends with, as the project spells it:
/// the longest matching suffix wins (`_m_per_n_s` before `_s`).
pub fn unit_of(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 14] = [
        ("_rad_per_m_s", "rad/(m s)"),
        ("_m_per_n_s", "m/(N s)"),
        ("_m_per_s2", "m/s^2"),
        ("_kg_m2", "kg m^2"),
        ("_m_s2", "m/s^2"),
        ("_rad_s", "rad/s"),
        ("_m_s", "m/s"),
        ("_rad", "rad"),
        ("_deg", "deg"),
        ("_nm", "N m"),
        ("_n", "N"),
        ("_m", "m"),
        ("_s", "s"),
        ("_hz", "Hz"),
    ];
    SUFFIXES
        .iter()
        .find(|(suffix, _)| name.ends_with(suffix))
        .map_or("", |(_, unit)| unit)
}

fn schema() -> Json {
    let schema = schemars::schema_for!(Settings);
    schema.as_value().clone()
}

/// The schema behind a `$ref`, or the schema itself.
fn resolve<'a>(root: &'a Json, s: &'a Json) -> &'a Json {
    match s.get("$ref").and_then(Json::as_str) {
        Some(r) => r
            .strip_prefix("#/$defs/")
            .and_then(|name| root.get("$defs").and_then(|d| d.get(name)))
            .unwrap_or(s),
        None => s,
    }
}

/// A doc comment on one line, its rustdoc links as plain code:
/// ``[`Self::x`]`` reads `` `x` ``, ``[`FootDamping`]`` `` `FootDamping` ``.
fn one_line(text: &str) -> String {
    let mut out = text.split_whitespace().collect::<Vec<_>>().join(" ");
    while let Some(start) = out.find("[`") {
        let Some(len) = out[start..].find("`]") else {
            break;
        };
        let inner = &out[start + 2..start + len];
        let name = inner.rsplit("::").next().unwrap_or(inner).to_string();
        out.replace_range(start..start + len + 2, &format!("`{name}`"));
    }
    out
}

/// The names of a choice's schema, if it is one.
fn names_of(s: &Json) -> Option<Vec<String>> {
    let strings = |list: &Json| -> Vec<String> {
        list.as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|v| v.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    };
    if let Some(e) = s.get("enum") {
        return Some(strings(e));
    }
    let variants = s.get("oneOf").or_else(|| s.get("anyOf"))?.as_array()?;
    let mut names = Vec::new();
    for v in variants {
        if let Some(c) = v.get("const").and_then(Json::as_str) {
            names.push(c.to_string());
        } else if let Some(e) = v.get("enum") {
            names.extend(strings(e));
        }
    }
    Some(names)
}

/// Every setting and group, in the tree's order.
fn walk_schema() -> (Vec<SettingDoc>, Vec<GroupDoc>) {
    let root = schema();
    let mut settings = Vec::new();
    let mut groups = Vec::new();
    // The tree's order is the fields' order: follow the flattened defaults.
    for (path, value) in tree::flatten(&Settings::default()) {
        let mut node = &root;
        let mut doc = String::new();
        let mut prefix = String::new();
        for key in path.split('.') {
            let object = resolve(&root, node);
            let Some(field) = object.get("properties").and_then(|p| p.get(key)) else {
                break;
            };
            doc = field
                .get("description")
                .and_then(Json::as_str)
                .map(one_line)
                .unwrap_or_default();
            let here = if prefix.is_empty() {
                key.to_string()
            } else {
                format!("{prefix}.{key}")
            };
            let target = resolve(&root, field);
            if target.get("properties").is_some()
                && !groups.iter().any(|g: &GroupDoc| g.path == here)
            {
                let group_doc = if doc.is_empty() {
                    target
                        .get("description")
                        .and_then(Json::as_str)
                        .map(one_line)
                        .unwrap_or_default()
                } else {
                    doc.clone()
                };
                groups.push(GroupDoc {
                    path: here.clone(),
                    doc: group_doc,
                });
            }
            node = field;
            prefix = here;
        }
        let leaf = resolve(&root, node);
        let choices = names_of(leaf).unwrap_or_default();
        let name = path.rsplit('.').next().unwrap_or(&path);
        let default = value.to_string();
        settings.push(SettingDoc {
            unit: unit_of(name),
            path,
            doc,
            default,
            choices,
        });
    }
    // TOML writes a table's own keys before its sub-tables: each group's
    // settings together, groups in the order they first appear.
    let group_of = |s: &SettingDoc| {
        s.path
            .rsplit_once('.')
            .map_or(String::new(), |(g, _)| g.to_string())
    };
    let mut order: Vec<String> = Vec::new();
    for s in &settings {
        let g = group_of(s);
        if !order.contains(&g) {
            order.push(g);
        }
    }
    settings.sort_by_key(|s| order.iter().position(|g| *g == group_of(s)));
    (settings, groups)
}

/// The names a choice at `path` takes (`None`: not a choice).
pub(super) fn choices(path: &str) -> Option<Vec<String>> {
    let (settings, _) = walk_schema();
    settings
        .into_iter()
        .find(|s| s.path == path)
        .map(|s| s.choices)
        .filter(|c| !c.is_empty())
}

/// Wraps `text` into `# ` comment lines of at most 78 characters.
fn comment(text: &str, out: &mut String) {
    let mut line = String::from("#");
    for word in text.split_whitespace() {
        if line.len() + 1 + word.len() > 78 && line.len() > 1 {
            let _ = writeln!(out, "{line}");
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    if line.len() > 1 {
        let _ = writeln!(out, "{line}");
    }
}

impl Settings {
    /// Every setting, documented, in the tree's order.
    pub fn reference() -> Vec<SettingDoc> {
        walk_schema().0
    }

    /// The defaults as TOML, each setting under its doc and unit: a
    /// settings file to start from (`rehab config --defaults`).
    pub fn defaults_toml() -> String {
        let (settings, groups) = walk_schema();
        let mut out = String::new();
        comment(
            "rehab settings: every setting with its default. A file may hold any subset; \
             `rehab walk --config FILE` reads it, `--set PATH=VALUE` sets one.",
            &mut out,
        );
        let mut table = String::new();
        for s in &settings {
            let (group, key) = s.path.rsplit_once('.').unwrap_or(("", &s.path));
            if group != table {
                table = group.to_string();
                out.push('\n');
                if let Some(g) = groups.iter().find(|g| g.path == group) {
                    comment(&g.doc, &mut out);
                }
                let _ = writeln!(out, "[{group}]");
            }
            let mut doc = s.doc.clone();
            if !s.unit.is_empty() {
                let _ = write!(doc, " [{}]", s.unit);
            }
            if !s.choices.is_empty() {
                let _ = write!(doc, " One of: {}.", s.choices.join(", "));
            }
            comment(&doc, &mut out);
            let _ = writeln!(out, "{key} = {}", s.default);
        }
        out
    }

    /// The reference of every setting as a Markdown page (`docs/settings.md`).
    pub fn reference_markdown() -> String {
        let (settings, groups) = walk_schema();
        let mut out = String::from(
            "# Settings\n\n\
             Generated by `rehab config --markdown` from the doc comments of the settings tree \
             (`rehab_control::settings::Settings`); a test fails when this page and the code differ.\n\n\
             Every setting of a walk has a path in one tree. `rehab config --defaults` prints the \
             tree as a TOML file with every default; `rehab walk --config FILE` reads any subset of \
             it; `rehab walk --set PATH=VALUE` sets one setting (repeatable, applied after the file). \
             The effective settings are saved in the MCAP log's metadata and replayed. The unit is \
             the name's suffix; where a name has none, the doc gives it (1/s, 1/s^2, or unitless).\n",
        );
        let mut table = String::new();
        for s in &settings {
            let (group, _) = s.path.rsplit_once('.').unwrap_or(("", &s.path));
            if group != table {
                table = group.to_string();
                let _ = writeln!(out, "\n## `{group}`\n");
                if let Some(g) = groups.iter().find(|g| g.path == group) {
                    if !g.doc.is_empty() {
                        let _ = writeln!(out, "{}\n", g.doc);
                    }
                }
                let _ = writeln!(out, "| setting | default | unit | meaning |");
                let _ = writeln!(out, "|---|---|---|---|");
            }
            let mut doc = s.doc.replace('|', "\\|");
            if !s.choices.is_empty() {
                let _ = write!(doc, " One of: `{}`.", s.choices.join("`, `"));
            }
            let _ = writeln!(
                out,
                "| `{}` | `{}` | {} | {} |",
                s.path, s.default, s.unit, doc
            );
        }
        out
    }
}
