use super::*;

fn table() -> ParameterTable {
    ParameterTable::new(vec![
        Declared::writable("step_size_m", ParameterValue::Double(0.5), "step")
            .with_range(Range::double(0.0, f64::INFINITY))
            .with_constraints("> 0"),
        Declared::writable("count", ParameterValue::Integer(4), "n").with_range(Range::Integer {
            from: 0,
            to: 10,
            step: 2,
        }),
        Declared::read_only("world.robots", ParameterValue::Integer(50), "robots"),
        Declared::read_only("world.arena.width_m", ParameterValue::Double(4.0), "w"),
    ])
    .unwrap()
    .with_validator(Box::new(|name, v| match (name, v) {
        ("step_size_m", ParameterValue::Double(x)) if *x <= 0.0 => {
            Err("step_size_m must be > 0".into())
        }
        _ => Ok(()),
    }))
}

#[test]
fn sets_are_checked_against_type_range_read_only_and_the_node() {
    let t = table();
    assert_eq!(
        t.check("step_size_m", ParameterValue::Double(0.3)),
        Ok(ParameterValue::Double(0.3))
    );
    // An integer is taken as a double.
    assert_eq!(
        t.check("step_size_m", ParameterValue::Integer(1)),
        Ok(ParameterValue::Double(1.0))
    );
    let refused = |name: &str, v: ParameterValue, needle: &str| {
        let e = t.check(name, v.clone()).unwrap_err();
        assert!(e.contains(needle), "{name} = {v:?}: {e}");
    };
    refused("step_size_m", ParameterValue::Double(f64::NAN), "finite");
    refused(
        "step_size_m",
        ParameterValue::Double(f64::INFINITY),
        "finite",
    );
    refused(
        "step_size_m",
        ParameterValue::Double(-1.0),
        "must be in [0, inf]",
    );
    refused("step_size_m", ParameterValue::Double(0.0), "> 0");
    refused(
        "step_size_m",
        ParameterValue::String("x".into()),
        "is a double, not a string",
    );
    refused("count", ParameterValue::Integer(3), "in steps of 2");
    refused("count", ParameterValue::Integer(12), "[0, 10]");
    assert!(t.check("count", ParameterValue::Integer(10)).is_ok());
    refused("world.robots", ParameterValue::Integer(5), "read-only");
    refused("gain", ParameterValue::Double(1.0), "not declared");
}

#[test]
fn bad_declarations_are_refused() {
    let d = |n: &str| Declared::read_only(n, ParameterValue::Integer(1), "");
    assert!(ParameterTable::new(vec![d("a"), d("a")]).is_err());
    for bad in ["", "a..b", "1a", "a-b", "a.2"] {
        assert!(ParameterTable::new(vec![d(bad)]).is_err(), "{bad:?}");
    }
    let out = Declared::writable("x", ParameterValue::Double(5.0), "")
        .with_range(Range::double(0.0, 1.0));
    assert!(ParameterTable::new(vec![out]).is_err());
}

#[test]
fn list_get_types_and_describe_answer_as_rclcpp() {
    let t = table();
    let all = t.list(&[], 0);
    assert_eq!(
        all.names,
        [
            "count",
            "step_size_m",
            "world.arena.width_m",
            "world.robots"
        ]
    );
    assert_eq!(all.prefixes, ["world.arena", "world"]);
    assert_eq!(t.list(&[], 1).names, ["count", "step_size_m"]);
    assert_eq!(t.list(&["world".into()], 1).names, ["world.robots"]);
    assert_eq!(t.list(&["world".into()], 0).names.len(), 2);
    let names: Vec<String> = ["count", "nope"].map(String::from).into();
    let values = t.get(&names);
    assert_eq!(values[0].int_value, 4);
    assert_eq!(values[1].ptype, 0);
    assert_eq!(t.types(&names), [2, 0]);
    let d = t.describe(&["step_size_m".into(), "world.robots".into(), "nope".into()]);
    assert_eq!(d[0].r#type, 3);
    assert!(!d[0].read_only);
    assert_eq!(d[0].floating_point_range.len(), 1);
    assert_eq!(d[0].floating_point_range[0].to_value, f64::INFINITY);
    assert_eq!(d[0].additional_constraints, "> 0");
    assert!(d[1].read_only);
    assert!(d[1].floating_point_range.is_empty() && d[1].integer_range.is_empty());
    assert_eq!(d[2].r#type, 0);
    assert!(d[2].description.contains("not declared"));
}

#[derive(Serialize)]
struct Inner {
    lockstep_timeout: std::time::Duration,
    progress_every: Option<std::time::Duration>,
    readers: Vec<String>,
    table: Vec<[f64; 2]>,
    ids: Vec<u32>,
}

#[derive(Serialize)]
struct Settings {
    robots: usize,
    world_seed: u64,
    big: u64,
    rate: f64,
    name: String,
    on: bool,
    options: Inner,
    skipped: u8,
}

#[test]
fn settings_become_read_only_parameters_named_by_their_path() {
    let s = Settings {
        robots: 50,
        world_seed: 7,
        big: u64::MAX,
        rate: 1.0,
        name: "x".into(),
        on: true,
        options: Inner {
            lockstep_timeout: std::time::Duration::from_millis(200),
            progress_every: None,
            readers: vec![],
            table: vec![[0.0, 1.0]],
            ids: vec![1, 2],
        },
        skipped: 1,
    };
    let p = settings_parameters(&s, &["skipped"], "test_node").unwrap();
    let get = |n: &str| p.iter().find(|d| d.name == n).map(|d| d.value.clone());
    assert_eq!(get("robots"), Some(ParameterValue::Integer(50)));
    assert_eq!(get("world_seed"), Some(ParameterValue::String("7".into())));
    assert_eq!(
        get("big"),
        Some(ParameterValue::String(u64::MAX.to_string()))
    );
    assert_eq!(get("rate"), Some(ParameterValue::Double(1.0)));
    assert_eq!(get("on"), Some(ParameterValue::Boolean(true)));
    assert_eq!(
        get("options.lockstep_timeout_s"),
        Some(ParameterValue::Double(0.2))
    );
    assert_eq!(get("options.progress_every_s"), None);
    assert_eq!(
        get("options.readers"),
        Some(ParameterValue::StringArray(vec![]))
    );
    assert_eq!(
        get("options.table"),
        Some(ParameterValue::String("[[0.0,1.0]]".into()))
    );
    assert_eq!(
        get("options.ids"),
        Some(ParameterValue::IntegerArray(vec![1, 2]))
    );
    assert_eq!(get("skipped"), None);
    assert!(p.iter().all(|d| d.read_only));
    assert!(ParameterTable::new(p).is_ok());
}
