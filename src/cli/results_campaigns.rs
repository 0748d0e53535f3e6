//! Section 7 of `rehab results`: the full body's campaigns, as they were
//! run (`DIR/campaigns/NAME/`: the spec `campaign.toml` and the report of
//! `rehab campaign report`, `report/cells.csv`, `report/cells.md` and the
//! heat maps). Nothing is run here: a campaign of hundreds of walks is run
//! on its own (`rehab campaign run`), and its report is copied in.
use std::fmt::Write as _;
use std::path::Path;

/// Walks and walks that stood per strategy, from a report's `cells.csv`
/// (the `strategy`, `walks` and `stood` columns; all walks under `""`
/// when the campaign does not vary the strategy).
/// The fields of one CSV line: commas inside double quotes (a push
/// `"50,90,1.5"`) belong to the field, and `""` inside quotes is a quote.
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                if let Some(f) = out.last_mut() {
                    f.push('"');
                }
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => {
                if let Some(f) = out.last_mut() {
                    f.push(c);
                }
            }
        }
    }
    out
}

fn totals(csv: &str) -> Vec<(String, u64, u64)> {
    let mut lines = csv.lines();
    let Some(head) = lines.next() else {
        return Vec::new();
    };
    let cols = fields(head);
    let at = |name: &str| cols.iter().position(|c| c == name);
    let (Some(walks), Some(stood)) = (at("walks"), at("stood")) else {
        return Vec::new();
    };
    let strategy = at("strategy");
    let mut out: Vec<(String, u64, u64)> = Vec::new();
    for line in lines {
        let f = fields(line);
        let key = strategy.and_then(|i| f.get(i)).cloned().unwrap_or_default();
        let n = f
            .get(walks)
            .and_then(|x| x.parse::<u64>().ok())
            .unwrap_or(0);
        let k = f
            .get(stood)
            .and_then(|x| x.parse::<u64>().ok())
            .unwrap_or(0);
        match out.iter_mut().find(|(s, _, _)| *s == key) {
            Some(t) => {
                t.1 += n;
                t.2 += k;
            }
            None => out.push((key, n, k)),
        }
    }
    out
}

/// The campaign's name, from its spec's `[campaign] name`.
fn name_of(spec: &str) -> Option<String> {
    let doc: toml::Table = spec.parse().ok()?;
    doc.get("campaign")?
        .get("name")?
        .as_str()
        .map(str::to_string)
}

/// The section, or an empty string when `dir/campaigns` holds none.
pub fn section(dir: &Path) -> String {
    let root = dir.join("campaigns");
    let Ok(entries) = std::fs::read_dir(&root) else {
        return String::new();
    };
    let mut names: Vec<_> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("report/cells.md").is_file())
        .collect();
    if names.is_empty() {
        return String::new();
    }
    names.sort();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## 7. The full body under the device's sensor noise, as probabilities\n\n\
         Campaigns of walks (`rehab campaign`, docs/campaigns.md): per cell the walks that ran, the walks \
         that stood, and the probability of standing with its 95 % Wilson interval. Each is copied from \
         `rehab campaign report` of the spec shown; a campaign cut short covers its cells evenly (the \
         noise seed is its outermost factor), so the counts per cell can be below the spec's seeds. In the Fig. 6 \
         campaign the cells with `level x length` above the single support's 0.65 s after the wave's start \
         are the seed's white cells (the wave outlasts the nominal single support); they are run, not \
         left out.\n"
    );
    for p in names {
        let spec = std::fs::read_to_string(p.join("campaign.toml")).unwrap_or_default();
        let folder = p
            .file_name()
            .map(|f| f.to_string_lossy().to_string())
            .unwrap_or_default();
        let name = name_of(&spec).unwrap_or_else(|| folder.clone());
        let cells = std::fs::read_to_string(p.join("report/cells.md")).unwrap_or_default();
        let csv = std::fs::read_to_string(p.join("report/cells.csv")).unwrap_or_default();
        let _ = writeln!(md, "### {name}\n");
        let page = dir.parent().unwrap_or(Path::new(""));
        let rel = |f: &Path| f.strip_prefix(page).unwrap_or(f).display().to_string();
        let _ = writeln!(
            md,
            "`rehab campaign run campaigns/{folder}.toml --out DIR`, then `rehab campaign report DIR` \
             (the spec as run: [{0}]({0})).\n",
            rel(&p.join("campaign.toml"))
        );
        let t = totals(&csv);
        if !t.is_empty() {
            let parts: Vec<String> = t
                .iter()
                .map(|(s, n, k)| {
                    if s.is_empty() {
                        format!("{k} of {n} walks stood")
                    } else {
                        format!("{} stood in {k} of {n} walks", s.to_uppercase())
                    }
                })
                .collect();
            let _ = writeln!(md, "Over every cell: {}.\n", parts.join("; "));
        }
        md.push_str(&cells);
        md.push('\n');
        let mut pngs: Vec<_> = std::fs::read_dir(p.join("report"))
            .map(|r| {
                r.filter_map(Result::ok)
                    .map(|e| e.path())
                    .filter(|f| f.extension().is_some_and(|x| x == "png"))
                    .collect()
            })
            .unwrap_or_default();
        pngs.sort();
        for png in pngs {
            let _ = writeln!(md, "![{name}]({})\n", rel(&png));
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn totals_add_up_per_strategy() {
        let csv = "strategy,profile.level,walks,stood\nop,0.5,3,1\ntr,0.5,3,3\nop,0.6,2,2\n";
        assert_eq!(
            totals(csv),
            vec![("op".to_string(), 5, 3), ("tr".to_string(), 3, 3)]
        );
        assert_eq!(
            totals("label,walks,stood\nA,3,2\nB,3,0\n"),
            vec![(String::new(), 6, 2)]
        );
        assert!(totals("").is_empty());
        // A push is quoted: its commas are not columns.
        assert_eq!(
            totals("strategy,push,walks,stood\nop,\"50,0,1.5\",3,2\nop,\"50,90,1.5\",3,1\n"),
            vec![("op".to_string(), 6, 3)]
        );
        assert_eq!(fields("a,\"b,\"\"c\"\"\",d"), ["a", "b,\"c\"", "d"]);
        assert_eq!(name_of("[campaign]\nname = \"x\"\n").as_deref(), Some("x"));
    }

    /// The committed page holds the section as the committed reports make it.
    #[test]
    fn the_results_page_holds_the_committed_campaigns() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let section = section(&root.join("docs/results"));
        let page = std::fs::read_to_string(root.join("docs/results.md")).unwrap();
        assert!(
            page.contains(&section),
            "docs/results.md lacks the campaigns section: `rehab results --campaigns-section` prints it"
        );
    }
}
