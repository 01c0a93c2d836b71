use super::*;

fn cyl() -> Cylinder {
    Cylinder::from_mm(80.0, 25.0, 100.0).unwrap()
}

#[test]
fn default_catalogue_parses_sorted_with_c_from_the_nominal_flow() {
    let c = parse(DEFAULT_CATALOGUE).unwrap();
    assert_eq!(default().unwrap(), c);
    let flows: Vec<f64> = c.iter().map(|v| v.nominal_flow_l_min).collect();
    assert_eq!(flows, [100.0, 250.0, 500.0, 700.0, 1000.0, 2000.0]);
    // generic-700: b = 0.3, m = 0.5: C = 2.75298e-8 m³/(s·Pa) (by hand in iso6358's tests).
    let v = &c[3];
    assert_eq!(v.name, "generic-700");
    assert!((v.sonic_conductance_m3_per_s_pa / 2.752_98e-8 - 1.0).abs() < 1e-5);
    assert!(DEFAULT_CATALOGUE.contains("GENERIC") && DEFAULT_CATALOGUE.contains("Not any vendor"));
}

/// By hand, generic-700 on D = 80/d = 25 at p1 = 0.5 MPa, p2 = 0.2 MPa (T0 = T_ANR, so
/// v_i = C·p_ANR·P_u·ψ_i/(p_i·A_i)):
/// supply: ψ(0.5/0.7 = 0.714286) = √(1 − (0.414286/0.7)²) = 0.806058,
///   v1 = 2.75298e-8·1e5·0.7e6·0.806058/(0.5e6·5.02655e-3) = 0.618056 m/s;
/// exhaust: ψ(0.1/0.2 = 0.5) = √(1 − (0.2/0.7)²) = 0.958315,
///   v2 = 2.75298e-8·1e5·0.958315/4.53574e-3 = 0.581661 m/s: the exhaust edge limits.
#[test]
fn steady_speed_by_hand() {
    let p = Params::defaults().unwrap();
    let c = default().unwrap();
    let v = steady_speed(&c[3], &p, &cyl(), 0.5e6, 0.2e6);
    assert!((v / 0.581_661 - 1.0).abs() < 1e-5, "{v}");
    // No drop the right way: no speed.
    assert!(steady_speed(&c[3], &p, &cyl(), 0.7e6, 0.2e6) <= 0.0);
    assert!(steady_speed(&c[3], &p, &cyl(), 0.5e6, 0.1e6) <= 0.0);
}

#[test]
fn smallest_for_speed_picks_the_first_that_reaches() {
    let p = Params::defaults().unwrap();
    let c = default().unwrap();
    let speeds: Vec<f64> = c
        .iter()
        .map(|v| steady_speed(v, &p, &cyl(), 0.5e6, 0.2e6))
        .collect();
    // Larger valves are faster.
    assert!(speeds.windows(2).all(|w| w[0] < w[1]), "{speeds:?}");
    // Just above generic-500's speed: generic-700, at its speed 0.581661 m/s.
    let (v, s) = smallest_for_speed(&c, &p, &cyl(), 0.5e6, 0.2e6, speeds[2] * 1.001).unwrap();
    assert_eq!(v.name, "generic-700");
    assert_eq!(s, speeds[3]);
    // Exactly a valve's speed: that valve.
    assert_eq!(
        smallest_for_speed(&c, &p, &cyl(), 0.5e6, 0.2e6, speeds[0])
            .unwrap()
            .0
            .name,
        "generic-100"
    );
    // Beyond the largest, or NaN: none.
    assert!(smallest_for_speed(&c, &p, &cyl(), 0.5e6, 0.2e6, speeds[5] * 1.01).is_none());
    assert!(smallest_for_speed(&c, &p, &cyl(), 0.5e6, 0.2e6, f64::NAN).is_none());
    assert!(smallest_for_speed(&[], &p, &cyl(), 0.5e6, 0.2e6, 0.1).is_none());
}

#[test]
fn malformed_catalogues_are_refused_naming_the_entry() {
    let e = parse("{").unwrap_err().to_string();
    assert!(
        e.starts_with("parameter `valve catalogue` = not a valve catalogue:"),
        "{e}"
    );
    assert!(parse(r#"{"valves": []}"#).is_err());
    assert!(parse(r#"{"valves": [{"name": "a"}]}"#).is_err());
    let one = |q: &str, b: &str, m: &str| {
        format!(
            r#"{{"valves": [{{"name": "x", "nominal_flow_l_min": {q}, "critical_pressure_ratio": {b}, "subsonic_index": {m}}}]}}"#
        )
    };
    let e = parse(&one("-5", "0.3", "0.5")).unwrap_err().to_string();
    assert_eq!(
        e,
        "parameter `valves[0].nominal_flow_l_min` = -5: out of range: must be in [0.001, 1e7] l/min ANR"
    );
    let e = parse(&one("100", "1", "0.5")).unwrap_err().to_string();
    assert_eq!(
        e,
        "parameter `valves[0].critical_pressure_ratio` = 1: out of range: must be in (0, 1)"
    );
    let e = parse(&one("100", "0.3", "0")).unwrap_err().to_string();
    assert_eq!(
        e,
        "parameter `valves[0].subsonic_index` = 0: out of range: must be in (0, 10]"
    );
    assert!(parse(&one("100", "0.3", "0.5").replace("\"x\"", "\" \"")).is_err());
    // An unknown field is a typo, refused.
    assert!(parse(&one("100", "0.3", "0.5").replace("\"name\"", "\"nam\"")).is_err());
}

/// A byte-order mark is skipped (as in a parameter file); two entries of one name, a name
/// with a control character and a nominal flow whose C leaves C's range are refused naming
/// the entry. C for 0.001 l/min at b = 0.3, m = 0.5: ψ(6/7) = [1 − ((6/7 − 0.3)/0.7)²]^0.5 =
/// 0.605404, C = (0.001/60000)/(0.7e6·0.605404) = 3.933e-14 < 1e-13.
#[test]
fn bom_duplicate_names_control_characters_and_conductance_range() {
    let v = |name: &str, q: f64| {
        format!(
            r#"{{"name": {}, "nominal_flow_l_min": {q}, "critical_pressure_ratio": 0.3, "subsonic_index": 0.5}}"#,
            serde_json::to_string(name).unwrap()
        )
    };
    let one = format!(r#"{{"valves": [{}]}}"#, v("a", 100.0));
    assert_eq!(
        parse(&format!("\u{feff}{one}")).unwrap(),
        parse(&one).unwrap()
    );
    let e = parse(&format!(
        r#"{{"valves": [{}, {}]}}"#,
        v("a", 100.0),
        v("a ", 200.0)
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("parameter `valves[1].name` = \"a \": the name of valves[0]"),
        "{e}"
    );
    for bad in ["a\nb", "\tx", "x\u{1b}", "x\u{2028}"] {
        let e = parse(&format!(r#"{{"valves": [{}]}}"#, v(bad, 100.0)))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("valves[0].name") && e.contains("control character"),
            "{e}"
        );
    }
    let e = parse(&format!(r#"{{"valves": [{}]}}"#, v("t", 0.001)))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("parameter `valves[0].nominal_flow_l_min` = 0.001: gives C = 3.933e-14"),
        "{e}"
    );
    assert!(parse(&format!(r#"{{"valves": [{}]}}"#, v("t", 1e7))).is_err());
}
