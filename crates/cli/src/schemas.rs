//! JSON Schemas (draft 2020-12) of the result documents, generated from the
//! Rust types that write them (`schemars`), as published in
//! `docs/schemas/` (`cargo xtask schemas` writes them; a test fails when
//! the published files differ from these, and validates the documents the
//! programs write against them).
//!
//! The schemas describe what kinoplan *writes* (the serialisation
//! contract). Read back, the fixed-wing document accepts less: a minimal
//! document of `schema` and `waypoints` (see [`crate::fwdoc::read_document`]).

use schemars::generate::SchemaSettings;

/// Every object schema with named properties admits no others: a document
/// field the schema does not describe is a defect of one or the other.
fn close(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(o) => {
            if o.contains_key("properties") && !o.contains_key("additionalProperties") {
                o.insert("additionalProperties".into(), false.into());
            }
            for (_, x) in o.iter_mut() {
                close(x);
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(close),
        _ => {}
    }
}

/// `(file name, schema tag, schema text)` of every published document.
pub fn all() -> Vec<(&'static str, &'static str, String)> {
    let generator = || {
        SchemaSettings::draft2020_12()
            .for_serialize()
            .into_generator()
    };
    let pretty = |mut v: serde_json::Value, tag: &str, title: &str| {
        let o = v.as_object_mut().expect("a schema object");
        o.insert(
            "$id".into(),
            format!("https://example.invalid/kinoplan/{tag}").into(),
        );
        o.insert("title".into(), title.into());
        // The tag is a constant of each document.
        if let Some(props) = o.get_mut("properties").and_then(|p| p.as_object_mut()) {
            props.insert("schema".into(), serde_json::json!({"const": tag}));
        }
        close(&mut v);
        serde_json::to_string_pretty(&v).expect("a schema serialises") + "\n"
    };
    vec![
        (
            "kinoplan.fixedwing.plan-1.schema.json",
            crate::fwdoc::SCHEMA,
            pretty(
                generator()
                    .into_root_schema_for::<crate::fwdoc::FwPlanDoc>()
                    .to_value(),
                crate::fwdoc::SCHEMA,
                "planfw plan: the fixed-wing result document",
            ),
        ),
        (
            "kinoplan.arm.prune-1.schema.json",
            crate::armdoc::SCHEMA,
            pretty(
                generator()
                    .into_root_schema_for::<crate::armdoc::PruneDoc>()
                    .to_value(),
                crate::armdoc::SCHEMA,
                "planarm prune: the per-branch accessibility document",
            ),
        ),
        (
            "kinoplan.arm.tour-1.schema.json",
            crate::tourdoc::SCHEMA,
            pretty(
                generator()
                    .into_root_schema_for::<crate::tourdoc::TourDoc>()
                    .to_value(),
                crate::tourdoc::SCHEMA,
                "planarm tour: one trajectory through every reachable cut",
            ),
        ),
    ]
}
