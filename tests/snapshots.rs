//! Snapshot tests of the foundation subcommands' text and JSON, kept as reviewable insta
//! `.snap` files in `tests/snapshots/`. A snapshot only says that the output did not change;
//! beside each one, the numbers that matter are asserted against values derived here, from
//! the paper's formulas written out in this file (areas, valve gains, Eq. 24's coefficients,
//! Hurwitz minors, the force loop's first-order response, the cross-check settling times of
//! docs/paper.md). After an intended change of the output, review and accept the new
//! snapshots (`cargo insta review`, or `INSTA_UPDATE=always cargo test --test snapshots`
//! and read the diff of the `.snap` files).

use std::f64::consts::PI;

use assert_cmd::Command;
use serde_json::Value;

fn run(args: &[&str]) -> String {
    let out = Command::cargo_bin("pumpgrind")
        .expect("binary builds")
        .args(args)
        .assert()
        .success();
    String::from_utf8(out.get_output().stdout.clone()).expect("UTF-8 output")
}

fn run_json(args: &[&str]) -> Value {
    serde_json::from_str(&run(args)).expect("stdout is JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
    let rel = (got - want).abs() / want.abs();
    assert!(rel <= tol, "{what}: got {got}, want {want} (rel {rel:e})");
}

/// The default parameter set (docs/paper.md, Table 1) in SI, typed in from the paper and the
/// reconstruction, not read from the program.
struct Defaults {
    r: f64,
    k: f64,
    t0: f64,
    ps: f64,
    pa: f64,
    dp: f64,
    m: f64,
    mu: f64,
    dv: f64,
    ku: f64,
    f: f64,
    u_max: f64,
}

const P: Defaults = Defaults {
    r: 287.1,
    k: 1.4,
    t0: 293.15,
    ps: 0.7e6,
    pa: 0.1e6,
    dp: 0.02e6,
    m: 5.0,
    mu: 0.8,
    dv: 6e-3,
    ku: 2.998e-3,
    f: 20.0,
    u_max: 5.0,
};

/// The plant of one cylinder by hand (Eq. 12–24 with errata 2–4, 6–7 as in docs/paper.md).
#[derive(Debug)]
struct Hand {
    area1: f64,
    area2: f64,
    v1: f64,
    v2: f64,
    /// The volumes the model uses: V1, V2 (paper), Ai·(L/2 + l0) with the dead length (corrected).
    m1: f64,
    m2: f64,
    k1: f64,
    k3: f64,
    phi_supply: f64,
    phi_exhaust: f64,
    spring: f64,
    b0: f64,
    a3: f64,
    a2: f64,
    a1: f64,
}

fn critical_ratio() -> f64 {
    (2.0 / (P.k + 1.0)).powf(P.k / (P.k - 1.0))
}

/// Φ of Eq. 12, subsonic branch (both metering edges are subsonic at the default balance).
fn phi_subsonic(r: f64) -> f64 {
    assert!(r > critical_ratio());
    (P.k / (P.k - 1.0) * (r.powf(2.0 / P.k) - r.powf((P.k + 1.0) / P.k))).sqrt()
}

fn hand(d_mm: f64, rod_mm: f64, l_mm: f64, corrected: bool) -> Hand {
    let (d, rod, l) = (d_mm * 1e-3, rod_mm * 1e-3, l_mm * 1e-3);
    let p10 = P.ps - P.dp;
    let p20 = P.pa + P.dp;
    let area1 = PI * d * d / 4.0;
    let area2 = PI * (d * d - rod * rod) / 4.0;
    let (v1, v2) = (area1 * l / 2.0, area2 * l / 2.0);
    // The corrected variant is the linearisation of the nonlinear model, whose chambers keep
    // a dead volume Ai·l0 (l0 = dead_length_mm = 3 mm by default).
    let (m1, m2) = if corrected {
        (area1 * (l / 2.0 + 3e-3), area2 * (l / 2.0 + 3e-3))
    } else {
        (v1, v2)
    };
    // Eq. 16 at u = 0: ∂q/∂u = μ·π·d_v·K_u·P_up·√(2/(R·T0))·Φ(P_down/P_up).
    let gain = P.mu * PI * P.dv * P.ku * (2.0 / (P.r * P.t0)).sqrt();
    let phi_supply = phi_subsonic(p10 / P.ps);
    let phi_exhaust = phi_subsonic(P.pa / p20);
    let k1 = gain * P.ps * phi_supply;
    let k3 = gain * p20 * phi_exhaust;
    let rtk = P.r * P.t0 * P.k;
    let (spring, b0) = if corrected {
        (
            P.k * (p10 * area1 * area1 / m1 + p20 * area2 * area2 / m2),
            rtk * (k1 * area1 * m2 + k3 * area2 * m1),
        )
    } else {
        (
            4.0 * P.k * p10 * area1 / l,
            rtk * (k1 * area1 * v2 - k3 * area2 * v1),
        )
    };
    let vv = m1 * m2;
    Hand {
        area1,
        area2,
        v1,
        v2,
        m1,
        m2,
        k1,
        k3,
        phi_supply,
        phi_exhaust,
        spring,
        b0,
        a3: P.m * vv,
        a2: P.f * vv,
        a1: spring * vv,
    }
}

const BORES: [(f64, f64); 4] = [(80.0, 25.0), (50.0, 20.0), (32.0, 12.0), (25.0, 10.0)];
const STROKES: [f64; 4] = [100.0, 80.0, 50.0, 25.0];

/// Eq. 24's coefficients and the geometry in a `tf --json` cylinder against the hand model.
fn check_plant(v: &Value, h: &Hand) {
    let c = &v["cylinder"];
    assert_rel(f(&c["a1_m2"]), h.area1, 1e-12, "A1 = π·D²/4");
    assert_rel(f(&c["a2_m2"]), h.area2, 1e-12, "A2 = π·(D²−d²)/4");
    assert_rel(f(&c["v1_m3"]), h.v1, 1e-12, "V1 = A1·L/2");
    assert_rel(f(&c["v2_m3"]), h.v2, 1e-12, "V2 = A2·L/2");
    assert_rel(f(&v["valve"]["k1"]), h.k1, 1e-12, "K1");
    assert_rel(f(&v["valve"]["k3"]), h.k3, 1e-12, "K3");
    let k = &v["coefficients"];
    assert_rel(f(&k["air_spring_n_per_m"]), h.spring, 1e-12, "K_p");
    assert_rel(f(&k["b0"]), h.b0, 1e-12, "b0");
    assert_rel(f(&k["a3"]), h.a3, 1e-12, "a3 = M·V1·V2");
    assert_rel(f(&k["a2"]), h.a2, 1e-12, "a2 = f·V1·V2");
    assert_rel(f(&k["a1"]), h.a1, 1e-12, "a1 = K_p·V1·V2");
    // F/U after minreal is b0/(V1·V2·s) (erratum 9).
    let num = f(&v["force"]["num"][0]);
    let den = f(&v["force"]["den"][0]);
    assert_rel(num / den, h.b0 / (h.m1 * h.m2), 1e-10, "F/U = b0/(V1·V2·s)");
}

#[test]
fn tf_reference_text() {
    let text = run(&["tf", "--bore", "80", "--stroke", "100"]);
    insta::assert_snapshot!("tf_80_25_100_text", text);
    // The printed values are the hand values, in the text's 5-digit form.
    let h = hand(80.0, 25.0, 100.0, false);
    for (what, x) in [
        ("A1", h.area1),
        ("V2", h.v2),
        ("K1", h.k1),
        ("K3", h.k3),
        ("b0", h.b0),
        ("a1", h.a1),
    ] {
        let s = format!("{x:.4e}");
        assert!(text.contains(&s), "{what} = {s} not in\n{text}");
    }
    // The reference values of docs/paper.md, 5 significant digits.
    assert_rel(h.b0, 2.1341e-3, 5e-5, "b0 (docs/paper.md)");
    assert_rel(h.spring, 1.9141e5, 5e-5, "K_p (docs/paper.md)");
}

#[test]
fn tf_reference_json() {
    let v = run_json(&["tf", "--bore", "80", "--stroke", "100", "--json"]);
    insta::assert_json_snapshot!("tf_80_25_100_json", v);
    check_plant(&v, &hand(80.0, 25.0, 100.0, false));
    assert_eq!(v["variant"], "paper");
}

#[test]
fn tf_corrected_json() {
    let v = run_json(&[
        "tf",
        "--bore",
        "25",
        "--stroke",
        "25",
        "--variant",
        "corrected",
        "--json",
    ]);
    insta::assert_json_snapshot!("tf_25_10_25_corrected_json", v);
    check_plant(&v, &hand(25.0, 10.0, 25.0, true));
    // The corrected variant at the reference cylinder (docs/paper.md), with the 3 mm dead
    // length: b0 = 5.0486e-3.
    assert_rel(hand(80.0, 25.0, 100.0, true).b0, 5.0486e-3, 5e-5, "b0");
}

#[test]
fn tf_all_text() {
    let text = run(&["tf", "--all"]);
    insta::assert_snapshot!("tf_all_text", text);
    // Every row's resonance: ωn = √(K_p/M), ζ = f/(2·√(K_p·M)), from the hand model.
    let rows: Vec<Vec<&str>> = text
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .filter(|t| t.len() == 16 && t[0].parse::<f64>().is_ok())
        .collect();
    assert_eq!(rows.len(), 16);
    let mut i = 0;
    for (d, rod) in BORES {
        for l in STROKES {
            let h = hand(d, rod, l, false);
            let t = &rows[i];
            assert_eq!(
                (t[0], t[1], t[2]),
                (&*d.to_string(), &*rod.to_string(), &*l.to_string())
            );
            let wn: f64 = t[12].parse().unwrap();
            let zeta: f64 = t[13].parse().unwrap();
            assert_rel(wn, (h.spring / P.m).sqrt(), 5e-5, "ωn");
            // ζ is printed with 5 decimals.
            let want_zeta = P.f / (2.0 * (h.spring * P.m).sqrt());
            assert!((zeta - want_zeta).abs() <= 5e-6, "ζ {zeta} vs {want_zeta}");
            let kf: f64 = t[14].parse().unwrap();
            assert_rel(kf, h.b0 / (h.m1 * h.m2), 5e-5, "K_F = b0/(V1·V2)");
            i += 1;
        }
    }
    // The force loop's default goes through the contact: its F_c/U is named below the table
    // with the default contact (Ke = 1e5 N/m, Ce = 150 N·s/m, K_s = 1e-3 V/N); not with
    // --contact none, where the force loop is Eq. 27 alone.
    let note = text
        .lines()
        .find(|l| l.starts_with("Force through the contact"))
        .expect("the contact's line below the table");
    assert!(
        note.contains("Ke = 1.0000e5 N/m, Ce = 1.5000e2 N·s/m, K_s = 1.0000e-3 V/N"),
        "{note}"
    );
    assert!(note.contains("b0·(Ce·s + Ke)/(V1·V2·s·(M·s² + (f + Ce)·s + K_p + Ke))"));
    let none = run(&["tf", "--all", "--contact", "none"]);
    assert!(!none.contains("Force through the contact"), "{none}");
    let v = run_json(&["tf", "--all", "--json"]);
    let mut i = 0;
    for (d, rod) in BORES {
        for l in STROKES {
            check_plant(&v["cylinders"][i], &hand(d, rod, l, false));
            i += 1;
        }
    }
}

#[test]
fn linearize_text() {
    let text = run(&["linearize"]);
    insta::assert_snapshot!("linearize_text", text);
    let v = run_json(&["linearize", "--json"]);
    let h = hand(80.0, 25.0, 100.0, false);
    // (2/2.4)^3.5 = 0.528281787717174 (erratum 2: computed, not 0.528).
    assert!((critical_ratio() - 0.528_281_787_717_174).abs() < 1e-14);
    assert_rel(
        f(&v["critical_ratio"]),
        critical_ratio(),
        1e-14,
        "critical ratio",
    );
    assert_rel(
        f(&v["supply_edge"]["phi"]),
        h.phi_supply,
        1e-12,
        "Φ(P10/Ps)",
    );
    assert_rel(
        f(&v["exhaust_edge"]["phi"]),
        h.phi_exhaust,
        1e-12,
        "Φ(Pa/P20)",
    );
    assert_rel(f(&v["supply_edge"]["k1"]), h.k1, 1e-12, "K1");
    assert_rel(f(&v["exhaust_edge"]["k3"]), h.k3, 1e-12, "K3");
    // One-sided gains: u → 0⁺ is the paper's K1, K3; u → 0⁻ vents chamber 1 and fills
    // chamber 2 across choked edges: K1⁻ = c·P10·Φ*, K3⁻ = c·Ps·Φ* with the choked
    // Φ* = √(k/(k+1)·(2/(k+1))^(2/(k−1))) = 0.484178 and c = K1/(Ps·Φ(P10/Ps)).
    let os = &v["one_sided"];
    assert_rel(f(&os["positive"]["k1"]), h.k1, 1e-12, "K1+");
    assert_rel(f(&os["positive"]["k3"]), h.k3, 1e-12, "K3+");
    let choked = (P.k / (P.k + 1.0) * (2.0 / (P.k + 1.0)).powf(2.0 / (P.k - 1.0))).sqrt();
    let c = h.k1 / (P.ps * h.phi_supply);
    let (k1n, k3n) = (c * (P.ps - P.dp) * choked, c * P.ps * choked);
    assert_rel(f(&os["negative"]["k1"]), k1n, 1e-12, "K1-");
    assert_rel(f(&os["negative"]["k3"]), k3n, 1e-12, "K3-");
    assert_eq!(os["negative"]["regime_1"], "choked");
    assert_rel(
        f(&os["ratio"]["sum"]),
        (k1n + k3n) / (h.k1 + h.k3),
        1e-12,
        "(K1 + K3)-/(K1 + K3)+",
    );
    assert!(text.contains("K1 + K3 ×4.1527"), "{text}");
    // Eq. 16 is linear in u: the flow at the voltage limit is u_max·K1 (resp. K3).
    assert_rel(
        f(&v["supply_edge"]["flow_at_voltage_limit_kg_s"]),
        P.u_max * h.k1,
        1e-12,
        "q_m1(u_max)",
    );
    assert_rel(
        f(&v["exhaust_edge"]["flow_at_voltage_limit_kg_s"]),
        P.u_max * h.k3,
        1e-12,
        "q_m2(u_max)",
    );
    assert_eq!(f(&v["supply_edge"]["k2"]), 0.0, "erratum 8");
    assert!(text.contains(&format!("{:.6}", critical_ratio())));
}

#[test]
fn params_json() {
    let v = run_json(&["params", "--json"]);
    insta::assert_json_snapshot!("params_json", v);
    let p = &v["parameters"];
    // The values the paper states (§4.5, Eq. 3, Eq. 6) and the derived balance pressures.
    for (key, want) in [
        ("gas_constant_j_per_kg_k", P.r),
        ("isentropic_index", P.k),
        ("supply_pressure_mpa", P.ps / 1e6),
        ("atmospheric_pressure_mpa", P.pa / 1e6),
        ("balance_pressure_drop_mpa", P.dp / 1e6),
        ("load_mass_kg", P.m),
        ("valve_gain_m_per_v", P.ku),
    ] {
        assert_eq!(f(&p[key]["value"]), want, "{key}");
    }
    assert_rel(
        f(&p["rodless_pressure_mpa"]["derived_value"]),
        (P.ps - P.dp) / 1e6,
        1e-12,
        "P10 = Ps − Δp",
    );
    assert_rel(
        f(&p["rod_pressure_mpa"]["derived_value"]),
        (P.pa + P.dp) / 1e6,
        1e-12,
        "P20 = Pa + Δp",
    );
    let bores: Vec<(f64, f64)> = v["cylinders"]["bores"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| (f(&b["bore_mm"]), f(&b["rod_mm"])))
        .collect();
    assert_eq!(bores, BORES.to_vec());
    let strokes: Vec<f64> = v["cylinders"]["strokes_mm"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    assert_eq!(strokes, STROKES.to_vec());
    // Provenance points into the repository, never to files outside it (the outside names
    // are assembled so that this file does not itself name them).
    let text = v.to_string();
    let outside = [["NOT", "ES"].concat(), ["sha", "red/"].concat()];
    assert!(outside.iter().all(|o| !text.contains(o.as_str())), "{text}");
    assert!(text.contains("docs/paper.md"));
}

/// The Hurwitz data of one position loop against the hand model: the characteristic
/// polynomial a3·s³ + a2·s² + a1·s + b0, f_min = M·b0/(K_p·V1·V2), K_crit = a1·a2/(a3·b0),
/// ω_crit = √(a1/a3), and the minors of the normalised polynomial.
fn check_hurwitz(c: &Value, h: &Hand) {
    let ch: Vec<f64> = c["characteristic"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    for (got, want, what) in [
        (ch[0], h.a3, "a3"),
        (ch[1], h.a2, "a2"),
        (ch[2], h.a1, "a1"),
        (ch[3], h.b0, "b0"),
    ] {
        assert_rel(got, want, 1e-12, what);
    }
    assert_rel(
        f(&c["f_min"]),
        P.m * h.b0 / (h.spring * h.m1 * h.m2),
        1e-10,
        "f_min",
    );
    assert_rel(
        f(&c["k_crit"]),
        h.a1 * h.a2 / (h.a3 * h.b0),
        1e-10,
        "K_crit",
    );
    assert_rel(f(&c["w_crit"]), (h.a1 / h.a3).sqrt(), 1e-10, "ω_crit");
    // normalized(z) = characteristic(α·z)/(a3·α³): [1, a2/(a3·α), a1/(a3·α²), b0/(a3·α³)].
    let alpha = f(&c["scaling"]["alpha"]);
    let n = [
        1.0,
        h.a2 / (h.a3 * alpha),
        h.a1 / (h.a3 * alpha * alpha),
        h.b0 / (h.a3 * alpha.powi(3)),
    ];
    // Hurwitz minors of a cubic: Δ1 = c1, Δ2 = c1·c2 − c0·c3, Δ3 = c3·Δ2.
    let d2 = n[1] * n[2] - n[0] * n[3];
    let minors = c["minors"].as_array().unwrap();
    assert_rel(f(&minors[0]), n[1], 1e-10, "Δ1");
    assert_rel(f(&minors[1]), d2, 1e-10, "Δ2");
    assert_rel(f(&minors[2]), n[3] * d2, 1e-10, "Δ3");
    // Stable iff all minors are positive, i.e. f > f_min at K = 1.
    assert_eq!(c["stable"], P.f > P.m * h.b0 / (h.spring * h.m1 * h.m2));
}

#[test]
fn hurwitz_all_text() {
    let text = run(&["hurwitz"]);
    insta::assert_snapshot!("hurwitz_all_text", text);
    let v = run_json(&["hurwitz", "--json"]);
    let mut i = 0;
    for (d, rod) in BORES {
        for l in STROKES {
            check_hurwitz(&v["cylinders"][i], &hand(d, rod, l, false));
            i += 1;
        }
    }
    // f_min of docs/paper.md: 0.98 / 2.50 / 6.11 / 10.02 N·s/m for D = 80 / 50 / 32 / 25.
    for ((d, rod), want) in BORES.iter().zip([0.98, 2.50, 6.11, 10.02]) {
        let h = hand(*d, *rod, 100.0, false);
        let fmin = P.m * h.b0 / (h.spring * h.m1 * h.m2);
        assert!((fmin - want).abs() < 0.005, "D = {d}: {fmin}");
    }
}

#[test]
fn hurwitz_reference_json() {
    let v = run_json(&["hurwitz", "--bore", "80", "--stroke", "100", "--json"]);
    insta::assert_json_snapshot!("hurwitz_80_25_100_json", v);
    check_hurwitz(&v["cylinders"][0], &hand(80.0, 25.0, 100.0, false));
}

#[test]
fn step_all_text() {
    let text = run(&["step", "--all"]);
    insta::assert_snapshot!("step_all_text", text);
    // The cross-check settling times of docs/paper.md (4 digits), strokes 100/80/50/25.
    let want = [
        [20.00, 20.00, 20.00, 20.00],
        [7.811, 7.812, 7.812, 7.812],
        [3.191, 3.198, 3.202, 3.197],
        [1.998, 2.051, 1.993, 1.975],
    ];
    let v = run_json(&["step", "--all", "--json"]);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 16);
    for (i, c) in cases.iter().enumerate() {
        let (d, _) = BORES[i / 4];
        assert_eq!(f(&c["bore_mm"]), d);
        assert_eq!(f(&c["stroke_mm"]), STROKES[i % 4]);
        let ts = f(&c["step_info"]["settling_time"]);
        let w = want[i / 4][i % 4];
        // Half a unit of the last digit given.
        let half = if w >= 10.0 { 0.005 } else { 0.0005 };
        assert!(
            (ts - w).abs() <= half,
            "D = {d}, L = {}: {ts} vs {w}",
            STROKES[i % 4]
        );
    }
    // The D = 80 loop is dominated by its slow pole near −b0/a1, whose first-order 2 %
    // settling time ln(50)·a1/b0 is the 20 s K_u was fitted to (docs/paper.md).
    let h = hand(80.0, 25.0, 100.0, false);
    assert!((50f64.ln() * h.a1 / h.b0 - 20.0).abs() < 0.01);
}

#[test]
fn step_force_json() {
    // `--contact none`: the paper's Eq. 27, the snapshot as it was before the contact model.
    let v = run_json(&[
        "step",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--loop",
        "force",
        "--contact",
        "none",
        "--json",
    ]);
    insta::assert_json_snapshot!("step_force_80_100_json", v);
    // The closed force loop is first order (erratum 9): b0/(V1·V2·s + b0), pole
    // p = b0/(V1·V2). Its 10–90 % rise time is ln(9)/p and its 2 % settling time ln(50)/p.
    let h = hand(80.0, 25.0, 100.0, false);
    let p = h.b0 / (h.m1 * h.m2);
    let i = &v["cases"][0]["step_info"];
    assert_rel(f(&i["rise_time"]), 9f64.ln() / p, 1e-6, "rise time");
    assert_rel(
        f(&i["settling_time"]),
        50f64.ln() / p,
        1e-6,
        "settling time",
    );
    assert_eq!(f(&i["overshoot"]), 0.0);
    assert_eq!(f(&i["steady_state"]), 1.0);
    let den: Vec<f64> = v["cases"][0]["den"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    assert_eq!(den.len(), 2);
    assert_rel(den[1] / den[0], p, 1e-10, "closed-loop pole");
}

/// The force step through the contact (default): the Fig. 9 fit of docs/model.md, "Contact".
#[test]
fn step_force_contact_json() {
    let v = run_json(&[
        "step", "--bore", "80", "--stroke", "100", "--loop", "force", "--json",
    ]);
    insta::assert_json_snapshot!("step_force_contact_80_100_json", v);
    let i = &v["cases"][0]["step_info"];
    assert_rel(f(&i["settling_time"]), 0.3154, 1e-3, "settling time");
}
