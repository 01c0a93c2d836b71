//! Why a verdict is what it is and why the tuner stopped are typed values: the fields carry
//! the evidence, `Display` the sentence (the JSON `reason` / `stop_reason`).

use ctrlkit::Poly;
use ctrlkit::stability::{Basis, Minors, Roots, Verdict, analyze};
use ctrlkit::tune::{Limit, MAX_EVALUATIONS, StopReason};

fn analysed(desc: &[f64]) -> ctrlkit::stability::Stability {
    analyze(&Poly::from_descending(desc).unwrap()).unwrap()
}

#[test]
fn a_stable_cubic_is_stable_by_its_minors() {
    // s³ + 2s² + 3s + 4: Δ1 = 2, Δ2 = 2·3 − 1·4 = 2, Δ3 = 4·Δ2 = 8, all > 0.
    let s = analysed(&[1.0, 2.0, 3.0, 4.0]);
    assert_eq!(s.verdict, Verdict::Stable);
    let r = s.reason();
    let Basis::Decided {
        minors: Minors::AllPositive { smallest },
        roots: Roots::LeftHalfPlane,
    } = r.basis
    else {
        panic!("{r:?}");
    };
    assert!(smallest > 0.0);
    assert_eq!(r.exact, None);
    let text = r.to_string();
    assert!(
        text.starts_with("all Hurwitz minors are positive (smallest Δk/scale = "),
        "{text}"
    );
    assert!(
        text.ends_with(": all roots in the open left half-plane"),
        "{text}"
    );
}

#[test]
fn an_unstable_quadratic_names_its_negative_minor_and_rhp_roots() {
    // s² − 3s + 2 = (s − 1)(s − 2): Δ1 = −3 < 0, two roots in the right half-plane.
    let r = analysed(&[1.0, -3.0, 2.0]).reason();
    let Basis::Decided {
        minors: Minors::Negative { k, relative },
        roots: Roots::RightHalfPlane { rhp, imaginary },
    } = r.basis
    else {
        panic!("{r:?}");
    };
    assert_eq!((k, rhp, imaginary), (1, 2, 0));
    assert!(relative < 0.0);
    assert!(
        r.to_string()
            .ends_with("; Routh: 2 root(s) in the right half-plane"),
        "{r}"
    );
}

#[test]
fn an_undamped_quadratic_is_marginal() {
    // s² + 1: roots ±j, Δ1 = 0.
    let r = analysed(&[1.0, 0.0, 1.0]).reason();
    assert!(
        matches!(
            r.basis,
            Basis::Decided {
                minors: Minors::Zero { k: 1, .. },
                roots: Roots::Marginal { imaginary: 2 }
            }
        ),
        "{r:?}"
    );
    assert!(r.to_string().starts_with("Δ1 ≈ 0 (|Δ1|/scale = "), "{r}");
}

#[test]
fn a_constant_has_no_roots() {
    let r = analysed(&[3.0]).reason();
    assert_eq!(r.basis, Basis::Constant);
    assert_eq!(r.to_string(), "a constant polynomial has no roots");
}

#[test]
fn stop_reasons_print_as_before() {
    assert_eq!(StopReason::Met.to_string(), "met");
    assert_eq!(
        StopReason::Infeasible {
            binding: Limit::Overshoot
        }
        .to_string(),
        "infeasible: overshoot"
    );
    assert_eq!(
        StopReason::IterationLimit.to_string(),
        format!("iteration limit ({MAX_EVALUATIONS} designs or 2e7 work units)")
    );
    assert_eq!(StopReason::Met.describe(), "met");
}
