// SPDX-License-Identifier: MIT OR Apache-2.0
//! The reference tables are generated from the element's ParamSpecs and the core's parameter
//! declaration: the property table in docs/properties.md, the `tracker-params` fields, the
//! paper's symbols and the rules in docs/tracker-params.md. This test fails when they are
//! stale; `SPARSETRACK_REGENERATE_README=1 cargo test --test readme_tables` (or
//! `scripts/readme-tables.sh`) rewrites them.

use gst::glib;
use gst::prelude::*;

use gstsparsetrack::tracking::params::{ParamRange, PARAMS, RULES};
use gstsparsetrack::tracking::{Preset, TrackerParams};

fn init() {
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn type_and_range(p: &glib::ParamSpec) -> (String, String) {
    if let Some(p) = p.downcast_ref::<glib::ParamSpecDouble>() {
        return (
            "double".into(),
            format!("{} – {}", p.minimum(), p.maximum()),
        );
    }
    if let Some(p) = p.downcast_ref::<glib::ParamSpecUInt>() {
        return ("uint".into(), format!("{} – {}", p.minimum(), p.maximum()));
    }
    if let Some(p) = p.downcast_ref::<glib::ParamSpecUInt64>() {
        return (
            "uint64".into(),
            format!("{} – {}", p.minimum(), p.maximum()),
        );
    }
    if let Some(p) = p.downcast_ref::<glib::ParamSpecInt>() {
        return ("int".into(), format!("{} – {}", p.minimum(), p.maximum()));
    }
    if let Some(p) = p.downcast_ref::<glib::ParamSpecInt64>() {
        return ("int64".into(), format!("{} – {}", p.minimum(), p.maximum()));
    }
    if let Some(p) = p.downcast_ref::<glib::ParamSpecEnum>() {
        let nicks: Vec<_> = p
            .enum_class()
            .values()
            .iter()
            .map(|v| v.nick().to_string())
            .collect();
        return ("enum".into(), nicks.join(", "));
    }
    if p.value_type() == bool::static_type() {
        return ("bool".into(), String::new());
    }
    if p.value_type() == String::static_type() {
        return ("string".into(), String::new());
    }
    if p.value_type() == gst::Structure::static_type() {
        return ("structure".into(), "see tracker-params.md".into());
    }
    (p.value_type().name().to_string(), String::new())
}

fn default_text(p: &glib::ParamSpec) -> String {
    if let Some(d) = p.downcast_ref::<glib::ParamSpecDouble>() {
        return format!("{}", d.default_value());
    }
    let v = p.default_value();
    if let Ok(Some(s)) = v.get::<Option<String>>() {
        return format!("\"{s}\"");
    }
    if p.value_type() == String::static_type() {
        return "\"\"".into();
    }
    if p.value_type() == gst::Structure::static_type() {
        return "`params`".into();
    }
    if let Some((_, ev)) = glib::EnumValue::from_value(v) {
        return ev.nick().to_string();
    }
    v.serialize().map(|s| s.to_string()).unwrap_or_default()
}

fn properties_table() -> String {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    let mut lines = vec![
        "| Property | Type | Default | Range | Meaning |".to_string(),
        "|---|---|---|---|---|".to_string(),
    ];
    for p in e.list_properties().iter() {
        // ours, and qos because we change its default; fault-frames exists only in test builds
        if !(p.owner_type() == e.type_() || p.name() == "qos") || p.name() == "fault-frames" {
            continue;
        }
        let (ty, range) = type_and_range(p);
        // tracker-params lists its fields on further lines: they are the fields' own table
        let mut blurb = cell(
            p.blurb()
                .unwrap_or_default()
                .lines()
                .next()
                .unwrap_or_default(),
        );
        if p.name() == "tracker-params" {
            blurb.push_str(" Fields: see [tracker-params.md](tracker-params.md)");
        }
        if !p.flags().contains(glib::ParamFlags::WRITABLE) {
            blurb.push_str(" (read-only)");
        } else if !p.flags().contains(gst::PARAM_FLAG_MUTABLE_PLAYING) && p.name() != "qos" {
            blurb.push_str(" (not changeable while PLAYING)");
        }
        let default = if p.name() == "qos" {
            "false".to_string()
        } else {
            default_text(p)
        };
        lines.push(format!(
            "| `{}` | {ty} | {default} | {} | {blurb} |",
            p.name(),
            cell(&range)
        ));
    }
    lines.join("\n")
}

fn params_table() -> String {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    let (uav, paper) = (
        TrackerParams::preset(Preset::Uav),
        TrackerParams::preset(Preset::Paper),
    );
    let mut lines = vec![
        "| Field | Type | Range | `uav` | `paper` | Meaning | Paper |".to_string(),
        "|---|---|---|---|---|---|---|".to_string(),
    ];
    for d in PARAMS.iter().filter(|d| e.find_property(d.name).is_none()) {
        let ty = match d.range {
            ParamRange::Float { .. } => "double",
            ParamRange::Int { .. } => "int",
            ParamRange::Bool => "boolean",
            ParamRange::Choice(_) => "string",
        };
        let mut source = d.paper.to_string();
        if !d.alias.is_empty() {
            source.push_str(&format!(" (also `{}`)", d.alias));
        }
        lines.push(format!(
            "| `{}` | {ty} | {} | {} | {} | {} | {} |",
            d.name,
            cell(&d.range.describe()),
            d.get(&uav),
            d.get(&paper),
            cell(d.doc),
            cell(source.trim())
        ));
    }
    lines.join("\n")
}

/// The paper's symbols and the field each one sets.
fn symbols_table() -> String {
    let mut lines = vec![
        "| Paper | Field or property | Also accepted as |".to_string(),
        "|---|---|---|".to_string(),
    ];
    for d in PARAMS
        .iter()
        .filter(|d| !d.paper.is_empty() || !d.alias.is_empty())
    {
        let alias = if d.alias.is_empty() {
            String::new()
        } else {
            format!("`{}`", d.alias)
        };
        lines.push(format!(
            "| {} | `{}` | {alias} |",
            cell(if d.paper.is_empty() {
                "(none)"
            } else {
                d.paper
            }),
            d.name
        ));
    }
    lines.join("\n")
}

/// The rules between parameters, as a refusal states them.
fn rules_list() -> String {
    RULES
        .iter()
        .map(|r| format!("- {}", r.text))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The blurb's line on which fields to turn first.
fn worth_turning() -> String {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    let spec = e.find_property("tracker-params").unwrap();
    spec.blurb()
        .unwrap()
        .lines()
        .find(|l| l.starts_with("Worth turning"))
        .expect("the blurb says which fields to turn")
        .to_string()
}

/// Replaces the text between `<!-- NAME:begin -->` and `<!-- NAME:end -->`.
fn splice(readme: &str, name: &str, table: &str) -> String {
    let (begin, end) = (
        format!("<!-- {name}:begin -->"),
        format!("<!-- {name}:end -->"),
    );
    let (pre, rest) = readme
        .split_once(&begin)
        .unwrap_or_else(|| panic!("no {begin} marker"));
    let (_, post) = rest
        .split_once(&end)
        .unwrap_or_else(|| panic!("no {end} marker"));
    format!("{pre}{begin}\n{table}\n{end}{post}")
}

/// Rewrites (with SPARSETRACK_REGENERATE_README) or checks the generated parts of `file`.
fn check_generated(file: &str, parts: &[(&str, String)]) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let fresh = parts
        .iter()
        .fold(text.clone(), |t, (name, table)| splice(&t, name, table));
    if std::env::var_os("SPARSETRACK_REGENERATE_README").is_some() {
        std::fs::write(&path, &fresh).unwrap();
        return;
    }
    assert!(
        fresh == text,
        "{file}'s tables are stale: run scripts/readme-tables.sh"
    );
}

#[test]
fn reference_tables_match_the_element() {
    check_generated("docs/properties.md", &[("properties", properties_table())]);
    check_generated(
        "docs/tracker-params.md",
        &[
            ("worth-turning", worth_turning()),
            ("symbols", symbols_table()),
            ("rules", rules_list()),
            ("tracker-params", params_table()),
        ],
    );
}
