//! The pre-adduction of the shipped [i:] folds: both folds free, pushed together by
//! their lateral ends. The two folds carry equal and opposite contact resultants,
//! each balanced by the reaction at its clamped end (within 1%), and the contact
//! covers part of the 24 medial elements with a positive pressure.

use voxrs_phonation::case::Case;
use voxrs_phonation::preadduction::preadduction;

#[test]
fn shipped_vowel_i_folds_come_into_contact_in_equilibrium() {
    let path = format!("{}/../../cases/vowel_i.toml", env!("CARGO_MANIFEST_DIR"));
    let case = Case::load(&path).unwrap();
    let p = preadduction(&case, 4).unwrap();
    let (l, r) = (p.left_force_n_per_m, p.right_force_n_per_m);
    let (lr, rr) = (
        p.left_clamp_reaction_n_per_m,
        p.right_clamp_reaction_n_per_m,
    );
    eprintln!(
        "pre-adduction: {} of {} medial elements in contact, contact length {:.4} mm, max pressure \
         {:.1} Pa, left force {:?} N/m, right force {:?} N/m, clamp reactions {:?} / {:?} N/m, \
         Newton iterations per solve {:?}",
        p.contact_elements,
        p.medial_elements,
        p.contact_length_m * 1e3,
        p.max_contact_pressure_pa,
        l,
        r,
        lr,
        rr,
        p.newton_iterations
    );
    let pr: Vec<String> = p.contact.surfaces[0]
        .pressure_pa
        .iter()
        .map(|v| format!("{v:.0}"))
        .collect();
    eprintln!("left medial nodal pressures [Pa]: {}", pr.join(" "));
    assert_eq!(p.medial_elements, 24);
    assert!(p.contact_elements > 0 && p.contact_elements <= 24);
    assert!(p.contact_length_m > 0.0 && p.contact_length_m <= 3.5e-3);
    assert!(p.max_contact_pressure_pa > 0.0);
    // the left fold is pushed left (x < 0 side), the right one right
    assert!(l[0] < 0.0 && r[0] > 0.0, "{l:?} {r:?}");
    let scale = l[0].abs();
    assert!((l[0] + r[0]).abs() <= 0.01 * scale && (l[1] + r[1]).abs() <= 0.01 * scale);
    // each fold in equilibrium: clamp reaction + contact force = 0
    for (f, re) in [(l, lr), (r, rr)] {
        assert!(
            (f[0] + re[0]).abs() <= 0.01 * scale,
            "{f:?} vs reaction {re:?}"
        );
        assert!(
            (f[1] + re[1]).abs() <= 0.01 * scale,
            "{f:?} vs reaction {re:?}"
        );
    }
    assert!(p.contact.max_penetration_m <= p.pair.gap_tolerance_m());
}
