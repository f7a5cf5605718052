//! Each message struct serialises to JSON that validates against its schema in `schemas/`,
//! the schemas are valid draft 2020-12 schemas, struct and schema name the same fields, and
//! broken messages fail validation.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches may panic

mod record_support;

use gearsfd::record::{
    CaseFailure, CaseInfo, CaseSummary, DamperId, FloquetResult, LyapunovResult, MapResult, PoincareSet,
    RecordMessage, SfdPressure, StateBlock, SweepResult,
};
use record_support as s;
use serde_json::{Value, json};

fn schema_of<M: RecordMessage>() -> Value {
    serde_json::from_str(M::SCHEMA_JSON).unwrap()
}

fn errors<M: RecordMessage>(instance: &Value) -> Vec<String> {
    let schema = schema_of::<M>();
    let validator = jsonschema::validator_for(&schema).unwrap();
    validator.iter_errors(instance).map(|e| format!("{e} at {}", e.instance_path())).collect()
}

fn assert_valid<M: RecordMessage>(msg: &M) -> Value {
    let value = serde_json::to_value(msg).unwrap();
    let errs = errors::<M>(&value);
    assert!(errs.is_empty(), "{} does not validate: {errs:?}", M::SCHEMA_NAME);
    value
}

fn assert_valid_value<M: RecordMessage>(value: &Value) {
    let errs = errors::<M>(value);
    assert!(errs.is_empty(), "{} does not validate: {errs:?}", M::SCHEMA_NAME);
    serde_json::from_value::<M>(value.clone()).unwrap();
}

fn assert_invalid<M: RecordMessage>(value: Value, what: &str) {
    assert!(!errors::<M>(&value).is_empty(), "{}: {what} should fail validation", M::SCHEMA_NAME);
}

/// Walk `value` along `node` of `root`: every object has exactly the properties of its schema.
fn assert_mirrors(root: &Value, node: &Value, value: &Value, at: &str) {
    let node = match node.get("$ref").and_then(Value::as_str) {
        Some(reference) => {
            let pointer = reference.strip_prefix('#').unwrap();
            root.pointer(pointer).unwrap_or_else(|| panic!("{at}: unresolved {reference}"))
        }
        None => node,
    };
    if let (Some(props), Some(obj)) = (node.get("properties").and_then(Value::as_object), value.as_object()) {
        let mut fields: Vec<&String> = obj.keys().collect();
        let mut names: Vec<&String> = props.keys().collect();
        fields.sort();
        names.sort();
        assert_eq!(fields, names, "{at}: struct fields differ from the schema's properties");
        for (name, sub) in props {
            assert_mirrors(root, sub, &obj[name], &format!("{at}.{name}"));
        }
    }
    if let (Some(items), Some(first)) = (node.get("items"), value.as_array().and_then(|a| a.first())) {
        assert_mirrors(root, items, first, &format!("{at}[0]"));
    }
}

/// The schema's own checks, the struct-vs-schema field mirror, and three generic breakages.
fn check_type<M: RecordMessage>(full: &M) -> Value {
    check_type_with(full, &[])
}

/// As [`check_type`], for a type whose fields are exclusive by a variant (`/stability/lyapunov` by
/// `method`): `others` hold the fields `full` cannot, and the union of all is mirrored.
fn check_type_with<M: RecordMessage>(full: &M, others: &[&M]) -> Value {
    let schema = schema_of::<M>();
    assert!(jsonschema::meta::is_valid(&schema), "{} is not a valid JSON Schema", M::SCHEMA_NAME);
    assert_eq!(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");
    assert_eq!(schema["title"], M::SCHEMA_NAME);
    assert!(
        schema["$id"]
            .as_str()
            .unwrap()
            .starts_with(&format!("urn:gearsfd:schema:{}:", gearsfd::record::SCHEMA_VERSION))
    );
    assert_eq!(schema["additionalProperties"], false);

    let value = assert_valid(full);
    // Struct fields (with every optional field present) are exactly the schema's properties, at
    // every level of nesting.
    let mut union = value.clone();
    for other in others {
        for (k, v) in assert_valid(*other).as_object().unwrap() {
            union.as_object_mut().unwrap().entry(k.clone()).or_insert_with(|| v.clone());
        }
    }
    assert_mirrors(&schema, &schema, &union, M::SCHEMA_NAME);
    // Every property is documented.
    for (name, prop) in schema["properties"].as_object().unwrap() {
        let documented = prop.get("description").is_some() || prop.get("$ref").is_some();
        assert!(documented, "{}.{name} has no description", M::SCHEMA_NAME);
    }

    for required in schema["required"].as_array().unwrap() {
        let mut broken = value.clone();
        broken.as_object_mut().unwrap().remove(required.as_str().unwrap());
        assert_invalid::<M>(broken, &format!("missing {required}"));
    }
    let mut broken = value.clone();
    broken["unexpected_field"] = json!(1);
    assert_invalid::<M>(broken, "unknown field");
    // Reading refuses the unknown field too (deny_unknown_fields).
    let mut broken = value.clone();
    broken["unexpected_field"] = json!(1);
    assert!(serde_json::from_value::<M>(broken).is_err());
    value
}

#[test]
fn case_validates_and_breaks() {
    let v = check_type(&s::case(1, 1000.0));
    let mut b = v.clone();
    b["sweep_direction"] = json!("sideways");
    assert_invalid::<CaseInfo>(b, "unknown sweep direction");
    let mut b = v;
    b["system_period_s"] = json!(-1.0);
    assert_invalid::<CaseInfo>(b, "negative period");
}

#[test]
fn state_block_validates_and_breaks() {
    let v = check_type(&s::state_block_awkward(1));
    let mut b = v.clone();
    b["rows"][0].as_array_mut().unwrap().pop();
    assert_invalid::<StateBlock>(b, "15-value row");
    let mut b = v.clone();
    b["rows"][1][3] = json!("1.0");
    assert_invalid::<StateBlock>(b, "string in a row");
    let mut b = v.clone();
    b["state_names"][0] = json!("y1_m");
    assert_invalid::<StateBlock>(b.clone(), "state names out of order");
    let err = serde_json::from_value::<StateBlock>(b).unwrap_err().to_string();
    assert!(err.contains("state_names[0] is \"y1_m\""), "{err}");
    let mut b = v;
    b["rows"] = json!([]);
    assert_invalid::<StateBlock>(b, "empty block");
}

#[test]
fn poincare_validates_and_breaks() {
    let v = check_type(&s::poincare(1));
    let mut b = v;
    b["points"][2] = json!([1.0, 2.0]);
    assert_invalid::<PoincareSet>(b, "short point");
}

#[test]
fn sfd_pressure_validates_and_breaks() {
    let v = check_type(&s::pressure(1, DamperId::Second, 0.5));
    assert_eq!(v["damper_id"], 2);
    let mut b = v.clone();
    b["damper_id"] = json!(3);
    assert_invalid::<SfdPressure>(b.clone(), "damper 3");
    assert!(serde_json::from_value::<SfdPressure>(b).is_err());
    let mut b = v.clone();
    b["force_n"] = json!([1.0, 2.0, 3.0]);
    assert_invalid::<SfdPressure>(b, "3-component force");
    let mut b = v;
    b["cavitated_fraction"] = json!(1.5);
    assert_invalid::<SfdPressure>(b, "fraction above 1");
}

#[test]
fn floquet_validates_and_breaks() {
    let v = check_type(&s::floquet(1));
    let mut b = v.clone();
    b["bifurcation"] = json!("hopf");
    assert_invalid::<FloquetResult>(b, "unknown bifurcation type");
    let mut b = v.clone();
    b["bifurcation"] = json!("marginal");
    assert_valid_value::<FloquetResult>(&b);
    let mut b = v;
    b["orbit_state"].as_array_mut().unwrap().pop();
    assert_invalid::<FloquetResult>(b, "15-component orbit state");
}

#[test]
fn lyapunov_validates_and_breaks() {
    let floquet = check_type_with(&s::lyapunov_floquet(1), &[&s::lyapunov(1)]);
    let v = check_type_with(&s::lyapunov(1), &[&s::lyapunov_floquet(1)]);
    // the QR fields are required by method "qr" and refused by method "floquet", field by field
    for name in [
        "settle_periods",
        "accumulated_periods",
        "convergence_1_s",
        "history",
        "spread_1_s",
        "extensions",
        "from_orbit",
    ] {
        let mut b = v.clone();
        b.as_object_mut().unwrap().remove(name);
        assert_invalid::<LyapunovResult>(b, &format!("a QR spectrum without {name}"));
        let mut b = floquet.clone();
        b[name] = v[name].clone();
        assert_invalid::<LyapunovResult>(b.clone(), &format!("Floquet-derived exponents with {name}"));
        let m: LyapunovResult = serde_json::from_value(b).unwrap();
        assert_eq!(
            gearsfd::record::RecordMessage::invariant_violation(&m),
            Some(format!("{name} is present but method is \"floquet\" (QR fields only)"))
        );
    }
    let mut b = floquet.clone();
    b["pair_spread_1_s"] = json!(0.5);
    assert_invalid::<LyapunovResult>(b, "Floquet-derived exponents with a pair spread");
    let mut b = floquet.clone();
    b.as_object_mut().unwrap().remove("period_n");
    assert_invalid::<LyapunovResult>(b, "Floquet-derived exponents without the orbit's n");
    let mut b = v.clone();
    b["period_n"] = json!(1);
    assert_invalid::<LyapunovResult>(b, "a QR spectrum with period_n");
    let mut b = floquet.clone();
    b["method"] = json!("shooting");
    assert_invalid::<LyapunovResult>(b, "an unknown method");
    let mut b = v.clone();
    b["history"]["extra"] = json!(0);
    assert_invalid::<LyapunovResult>(b, "unknown history field");
    let mut b = v;
    b["exponents_1_s"] = json!(vec![0.0; 17]);
    assert_invalid::<LyapunovResult>(b, "17 exponents");
}

#[test]
fn summary_validates_and_breaks() {
    let v = check_type(&s::summary(1));
    assert_valid(&s::summary_minimal(1));
    let mut b = v.clone();
    b["ppv_um"]["x1_m"] = json!(-1.0);
    assert_invalid::<CaseSummary>(b, "negative PPV");
    let mut b = v.clone();
    b["mesh_force_stage1"].as_object_mut().unwrap().remove("max_n");
    assert_invalid::<CaseSummary>(b, "mesh force without max_n");
    let mut b = v;
    b["lambda_max_1_s"] = Value::Null;
    assert_invalid::<CaseSummary>(b, "null exponent");
}

#[test]
fn sweep_validates_and_breaks() {
    let v = check_type(&s::sweep(vec![1, 2]));
    let mut b = v.clone();
    b["bistable_ranges"][0].as_object_mut().unwrap().remove("hi_rpm");
    assert_invalid::<SweepResult>(b, "range with one end");
    let mut b = v.clone();
    b["bifurcation_events"][0]["change"] = json!("both");
    assert_invalid::<SweepResult>(b, "unknown stability change");
    let mut b = v;
    b["bifurcation_events"][0]["bifurcation"] = json!("none");
    assert_invalid::<SweepResult>(b, "event without a bifurcation");
}

#[test]
fn map_validates_and_breaks() {
    let v = check_type(&s::map());
    // the cell definition mirrors MapCell with every optional field present
    let schema = schema_of::<MapResult>();
    assert_mirrors(&schema, &schema["$defs"]["cell"], &v["directions"][0]["cells"][0][0], "cell");
    let mut b = v.clone();
    b["directions"][0]["cells"][0][0]["motion_class"] = json!("wobbly");
    assert_invalid::<MapResult>(b, "unknown motion class");
    let mut b = v.clone();
    b["directions"][0]["cells"][0][0]["support_force_max_n"] = json!([1.0, 2.0]);
    assert_invalid::<MapResult>(b, "two support forces");
    let mut b = v.clone();
    b["directions"][1]["direction"] = json!("sideways");
    assert_invalid::<MapResult>(b, "unknown direction");
    let mut b = v.clone();
    b["scale"] = json!("cubic");
    assert_invalid::<MapResult>(b, "unknown scale");
    let mut b = v;
    b["bistable"][0][0] = json!(1);
    assert_invalid::<MapResult>(b, "a number as a flag");
    // the shape invariant: rows = values, columns = speeds
    let mut m = s::map();
    m.directions[0].cells[1].pop();
    let why = gearsfd::record::RecordMessage::invariant_violation(&m).unwrap();
    assert!(why.contains("cells must be 2 rows"), "{why}");
}

#[test]
fn case_and_sweep_chain_is_key_and_value() {
    let v = serde_json::to_value(s::case(1, 1000.0)).unwrap();
    assert_eq!(v["chain"], json!({"key": "sfd.clearance_m", "value": 1.2e-4}));
    let mut b = v;
    b["chain"] = json!(3);
    assert_invalid::<CaseInfo>(b.clone(), "a v2-style chain index in chain");
    assert!(serde_json::from_value::<CaseInfo>(b).is_err());
    let v = serde_json::to_value(s::sweep(vec![1, 2])).unwrap();
    let mut b = v;
    b["chain"].as_object_mut().unwrap().remove("value");
    assert_invalid::<SweepResult>(b, "chain without a value");
}

#[test]
fn failure_validates_and_breaks() {
    let v = check_type(&s::failure(1));
    let mut b = v.clone();
    b["kind"] = json!("bad_luck");
    assert_invalid::<CaseFailure>(b, "unknown failure kind");
    let mut b = v;
    b["message"] = json!("");
    assert_invalid::<CaseFailure>(b, "empty message");
}

#[test]
fn schema_files_are_the_embedded_schemas() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let mut embedded: Vec<String> = gearsfd::record::TOPICS.iter().map(|t| t.2.to_owned()).collect();
    on_disk.sort();
    embedded.sort();
    assert_eq!(on_disk, embedded, "every schema file is embedded, and only those");
}

#[test]
fn modes_validates_and_breaks() {
    use gearsfd::record::{CaseChain, ModeInfo, ModesResult};
    let full = ModesResult {
        chain: Some(CaseChain { key: "sfd.clearance_m".into(), value: 1.2e-4 }),
        mesh_frequency_per_rpm_hz: [0.4, 0.15],
        modes: vec![ModeInfo { frequency_hz: 310.5, damping_ratio: 0.02 }],
    };
    let v = check_type(&full);
    let mut b = v.clone();
    b["mesh_frequency_per_rpm_hz"] = json!([0.4]);
    assert_invalid::<ModesResult>(b, "one mesh frequency");
    let mut b = v.clone();
    b["mesh_frequency_per_rpm_hz"] = json!([0.4, 0.0]);
    assert_invalid::<ModesResult>(b, "a zero mesh frequency");
    let mut b = v.clone();
    b["modes"][0]["frequency_hz"] = json!(-1.0);
    assert_invalid::<ModesResult>(b, "a negative frequency");
    let mut b = v;
    b["modes"][0].as_object_mut().unwrap().remove("damping_ratio");
    assert_invalid::<ModesResult>(b, "a mode without damping ratio");
    // the invariant: never more modes than states
    let mut m = full;
    m.modes = vec![ModeInfo { frequency_hz: 1.0, damping_ratio: 0.1 }; 17];
    let why = gearsfd::record::RecordMessage::invariant_violation(&m).unwrap();
    assert_eq!(why, "modes has 17 entries, at most 16");
}
