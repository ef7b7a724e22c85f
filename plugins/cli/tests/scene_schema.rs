//! `schemas/scene.schema.json`, the JSON Schema of the scene format, is what `shiftlab schema`
//! prints for the `shiftlab` binary's composition (this test fails when the committed file is out
//! of date, and rewrites it when `SHIFTLAB_WRITE_DOCS=1` is set), and it holds for every scene in
//! the tree: each scene, read by the loader the binary uses and written to JSON by serde,
//! validates. The schema describes the scene's JSON data model (serde's), which RON maps to field
//! for field. Its verdict is checked against serde's own reading of that JSON (the scene types,
//! with the binary's kinds in scope) on one change at a time of every field of every scene (a
//! field left out, a value of another type, an unknown field), and a misspelt field, a string
//! where a number belongs and an unregistered part kind are each rejected by the schema and, in
//! the RON text, by the loader.

mod support;
use support::{root, scenes};

use serde_json::{Value, json};
use shiftlab::scene::Scene;
use std::path::Path;
use std::process::Command;

/// The committed schema.
fn committed_schema() -> Value {
    let text = std::fs::read_to_string(root().join("schemas/scene.schema.json"))
        .expect("schemas/scene.schema.json");
    serde_json::from_str(&text).expect("the committed schema is JSON")
}

fn validator(schema: &Value) -> jsonschema::Validator {
    jsonschema::validator_for(schema).expect("the schema is a valid JSON Schema")
}

/// The schema's complaints about `value`, each with where it is.
fn errors(validator: &jsonschema::Validator, value: &Value) -> Vec<String> {
    validator
        .iter_errors(value)
        .map(|e| format!("{} at `{}`", e, e.instance_path()))
        .collect()
}

/// The places (JSON pointers) the schema complains about in `value`.
fn error_places(validator: &jsonschema::Validator, value: &Value) -> Vec<String> {
    validator
        .iter_errors(value)
        .map(|e| e.instance_path().to_string())
        .collect()
}

/// The scene at `path` as written (parsed by the loader's parser, no gain schedule applied), as
/// JSON.
fn written_json(app: &shiftlab::App, path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap();
    let scene = shiftlab::scene::parse(app.kinds(), &path.display().to_string(), &text)
        .unwrap_or_else(|e| panic!("{e}"));
    serde_json::to_value(&scene).unwrap()
}

/// Whether serde reads `value` as a scene with `app`'s kinds (the loader's reading of a scene's
/// JSON, as for a scene edited in memory).
fn serde_reads(app: &shiftlab::App, value: &Value) -> Result<Scene, String> {
    app.in_scope(|| serde_json::from_value::<Scene>(value.clone()))
        .map_err(|e| e.to_string())
}

/// The default scene's file.
fn default_scene() -> std::path::PathBuf {
    root().join("scenes/jeep_wj_45rfe_1_2.ron")
}

#[test]
fn the_committed_scene_schema_is_what_shiftlab_schema_prints() {
    let out = Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .arg("schema")
        .output()
        .expect("the shiftlab binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).expect("the schema is UTF-8");
    // The binary prints what the library makes for the binary's composition.
    let app = shiftlab_cli::app();
    assert_eq!(
        printed,
        shiftlab::scene::json_schema::json_schema_text(app.kinds())
    );
    let path = root().join("schemas/scene.schema.json");
    if std::env::var_os("SHIFTLAB_WRITE_DOCS").is_some() {
        std::fs::write(&path, &printed).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == printed,
        "{} is out of date: rerun with SHIFTLAB_WRITE_DOCS=1",
        path.display()
    );
    let schema: Value = serde_json::from_str(&printed).unwrap();
    jsonschema::meta::validate(&schema).expect("a valid draft 2020-12 schema");
    assert_eq!(
        schema["$schema"],
        "https://json-schema.org/draft/2020-12/schema"
    );
}

#[test]
fn every_family_offers_exactly_the_kinds_the_binary_registers() {
    use shiftlab::scene::channel::DynamicsKinds;
    use shiftlab::scene::kinds::{Family, KindRegistry};
    use shiftlab::scene::part::PartKinds;
    use shiftlab::shift::{Controllers, ShiftStrategies};

    fn names<F: Family>(kinds: &KindRegistry) -> Vec<String> {
        kinds
            .kinds::<F>()
            .names()
            .iter()
            .map(|n| n.to_string())
            .collect()
    }
    let app = shiftlab_cli::app();
    let schema = committed_schema();
    let offered = |family: &str| -> Vec<String> {
        schema["$defs"][family]["oneOf"]
            .as_array()
            .unwrap_or_else(|| panic!("{family} has no oneOf"))
            .iter()
            .map(|v| v["title"].as_str().unwrap().to_string())
            .collect()
    };
    let kinds = app.kinds();
    assert_eq!(offered("PartSpec"), names::<PartKinds>(kinds));
    assert_eq!(offered("ActuatorSpec"), names::<ShiftStrategies>(kinds));
    assert_eq!(offered("ControllerSpec"), names::<Controllers>(kinds));
    assert_eq!(offered("DynamicsSpec"), names::<DynamicsKinds>(kinds));
    // One kind of every plugin.
    assert!(offered("PartSpec").contains(&"BandBrake".to_string()));
    assert!(offered("ActuatorSpec").contains(&"ClutchToClutch".to_string()));
    assert!(offered("ControllerSpec").contains(&"LockupSlipControl".to_string()));
    assert!(offered("DynamicsSpec").contains(&"SecondOrderLag".to_string()));
}

#[test]
fn every_scene_in_the_tree_validates() {
    let app = shiftlab_cli::app();
    let validator = validator(&committed_schema());
    for path in scenes() {
        // As written, and as it runs (the loader's whole path: its gain schedule applied).
        let written = written_json(&app, &path);
        let loaded = app.load_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let running = serde_json::to_value(&loaded.scene).unwrap();
        for (what, value) in [("as written", &written), ("as loaded", &running)] {
            let errors = errors(&validator, value);
            assert!(
                errors.is_empty(),
                "{} ({what}) does not validate:\n{}",
                path.display(),
                errors.join("\n")
            );
        }
        // The JSON is the scene's data model: serde reads it back as the same scene.
        let back = serde_reads(&app, &written).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(serde_json::to_value(&back).unwrap(), written);
    }
}

/// The JSON pointers of `value`'s nodes below the root (of each array, its first two elements
/// only: tables are long and alike).
fn places(value: &Value, at: String, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let p = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                out.push(p.clone());
                places(v, p, out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate().take(2) {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                places(v, p, out);
            }
        }
        _ => {}
    }
}

/// Who judges a changed scene.
#[derive(Clone, Copy, PartialEq)]
enum Judge {
    /// The schema must agree with serde's reading.
    Serde,
    /// The schema must reject it: a struct written as an array of its fields, which serde's
    /// derived structs read from JSON (a sequence of the fields in order) but RON does not (it
    /// expects the struct's opening parenthesis), nor does the schema.
    Rejected,
}

/// Every change of one thing in `scene`: each field left out, an unknown field added to each
/// object, each value replaced by one of another type.
fn one_changes(scene: &Value) -> Vec<(String, Value, Judge)> {
    let mut at = Vec::new();
    places(scene, String::new(), &mut at);
    let mut changes = Vec::new();
    for p in &at {
        let (parent, key) = p.rsplit_once('/').unwrap();
        // A field left out (`parent` is "" for the top: the pointer of the whole document).
        if scene.pointer(parent).is_some_and(Value::is_object) {
            let mut v = scene.clone();
            let key = key.replace("~1", "/").replace("~0", "~");
            v.pointer_mut(parent)
                .and_then(Value::as_object_mut)
                .unwrap()
                .remove(&key);
            changes.push((format!("without {p}"), v, Judge::Serde));
        }
        let is_object = scene.pointer(p).is_some_and(Value::is_object);
        for replacement in [
            json!("x"),
            json!(-1),
            json!(0.5),
            json!(null),
            json!(true),
            json!([]),
        ] {
            let judge = if is_object && replacement.is_array() {
                Judge::Rejected
            } else {
                Judge::Serde
            };
            let mut v = scene.clone();
            *v.pointer_mut(p).unwrap() = replacement.clone();
            changes.push((format!("{p} = {replacement}"), v, judge));
        }
        if is_object {
            let mut v = scene.clone();
            v.pointer_mut(p)
                .and_then(Value::as_object_mut)
                .unwrap()
                .insert("not_a_field".into(), json!(1));
            changes.push((format!("{p} with an unknown field"), v, Judge::Serde));
        }
    }
    let mut v = scene.clone();
    v.as_object_mut()
        .unwrap()
        .insert("not_a_field".into(), json!(1));
    changes.push(("an unknown field at the top".into(), v, Judge::Serde));
    changes
}

#[test]
fn the_schema_and_the_loader_agree_on_every_field_of_every_scene() {
    let app = shiftlab_cli::app();
    let validator = validator(&committed_schema());
    let mut disagreements = Vec::new();
    let mut tried = 0;
    for path in scenes() {
        let scene = written_json(&app, &path);
        for (change, value, judge) in one_changes(&scene) {
            tried += 1;
            let schema_ok = validator.is_valid(&value);
            if judge == Judge::Rejected {
                if schema_ok {
                    disagreements.push(format!("{}: {change}: the schema accepts", path.display()));
                }
                continue;
            }
            let serde = serde_reads(&app, &value);
            if schema_ok != serde.is_ok() {
                disagreements.push(format!(
                    "{}: {change}: the schema {}, serde {}",
                    path.file_name().unwrap().to_string_lossy(),
                    if schema_ok { "accepts" } else { "rejects" },
                    match &serde {
                        Ok(_) => "accepts".to_string(),
                        Err(e) => format!("rejects ({e})"),
                    }
                ));
            }
        }
    }
    assert!(tried > 1000, "only {tried} changes tried");
    assert!(
        disagreements.is_empty(),
        "{} of {tried} changes judged differently:\n{}",
        disagreements.len(),
        disagreements
            .iter()
            .take(30)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// The default scene's RON text with `from` replaced by `to` (once; it must be there).
fn ron_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(default_scene()).unwrap();
    assert!(text.contains(from), "no `{from}` in the default scene");
    text.replacen(from, to, 1)
}

/// The loader's error on `text`, which it must reject.
fn loader_rejects(text: &str) -> String {
    let app = shiftlab_cli::app();
    match app.load_str("changed.ron", text) {
        Ok(_) => panic!("the loader accepted the changed scene"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_misspelt_field_is_rejected() {
    let app = shiftlab_cli::app();
    let validator = validator(&committed_schema());
    let mut scene = written_json(&app, &default_scene());
    let solver = scene["solver"].as_object_mut().unwrap();
    let tick = solver.remove("tick_s").unwrap();
    solver.insert("tik_s".into(), tick);
    assert_eq!(error_places(&validator, &scene), ["/solver"]);
    assert!(
        loader_rejects(&ron_with("tick_s: 0.001", "tik_s: 0.001")).contains("tik_s"),
        "the loader names the field"
    );

    // Inside a kind's body: the part no longer matches its kind.
    let mut scene = written_json(&app, &default_scene());
    let engine = scene["parts"][0]["Engine"].as_object_mut().unwrap();
    let throttle = engine.remove("throttle").unwrap();
    engine.insert("throtle".into(), throttle);
    assert_eq!(error_places(&validator, &scene), ["/parts/0"]);
    assert!(
        loader_rejects(&ron_with("throttle: \"throttle\"", "throtle: \"throttle\""))
            .contains("throtle")
    );
}

#[test]
fn a_string_where_a_number_belongs_is_rejected() {
    let app = shiftlab_cli::app();
    let validator = validator(&committed_schema());
    let mut scene = written_json(&app, &default_scene());
    scene["solver"]["duration_s"] = json!("6.0");
    assert_eq!(error_places(&validator, &scene), ["/solver/duration_s"]);
    loader_rejects(&ron_with("duration_s: 6.0", "duration_s: \"6.0\""));

    let mut scene = written_json(&app, &default_scene());
    scene["members"][0]["inertia_kgm2"] = json!("0.30");
    assert_eq!(
        error_places(&validator, &scene),
        ["/members/0/inertia_kgm2"]
    );
    loader_rejects(&ron_with("inertia_kgm2: 0.30", "inertia_kgm2: \"0.30\""));
}

#[test]
fn an_unregistered_part_kind_is_rejected() {
    let app = shiftlab_cli::app();
    let validator = validator(&committed_schema());
    let mut scene = written_json(&app, &default_scene());
    let part = scene["parts"][0].as_object_mut().unwrap();
    let body = part.remove("Engine").unwrap();
    part.insert("Turbocharger".into(), body);
    assert_eq!(error_places(&validator, &scene), ["/parts/0"]);
    assert!(loader_rejects(&ron_with("Engine(", "Turbocharger(")).contains("Turbocharger"));
}

#[test]
fn a_plugin_s_kind_is_in_the_schema_of_a_composition_that_registers_it() {
    // The band-brake scene's `BandBrake` part: the core alone does not know it.
    let path = root().join("plugins/band_brake/scenes/gm_a_body_440t4.ron");
    let scene = written_json(&shiftlab_cli::app(), &path);
    let core = shiftlab::App::new();
    let core_schema = shiftlab::scene::json_schema(core.kinds());
    let places = error_places(&validator(&core_schema), &scene);
    assert!(!places.is_empty(), "the core's schema accepts a BandBrake");
    assert!(
        places.iter().all(|p| p.starts_with("/parts/")),
        "{places:?}"
    );
    assert!(
        serde_reads(&core, &scene).is_err(),
        "nor does the core read it"
    );
    let with_plugin = shiftlab::App::new().with(shiftlab_band_brake::BandBrakePlugin);
    let schema = shiftlab::scene::json_schema(with_plugin.kinds());
    assert_eq!(errors(&validator(&schema), &scene), Vec::<String>::new());
}
