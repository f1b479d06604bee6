//! `plant.*` settings are looked up in the plant's own variable table.

use certificate::cli::settings;

#[test]
fn plant_settings_use_the_plants_names() {
    let s = settings(&[
        "plant.m[2]=0.3",
        "plant.D[3]=0.01",
        "plant.k_L=5",
        "plant.x_R=1.5",
        "plant.dist_amp[1]=2",
        "plant.dist_phase[3]=0.7",
        // In the plant's table, not in the certificate: accepted and ignored.
        "plant.q0[1]=0.1",
        "plant.tolerance=1e-9",
        "plant.u[2]=anything",
    ])
    .unwrap();
    let p = &s.problem;
    assert_eq!(p.plant.m[1], 0.3);
    assert_eq!(p.plant.d[2], 0.01);
    assert_eq!(p.plant.k_l, 5.0);
    assert_eq!(p.plant.x_r, 1.5);
    assert_eq!(p.disturbance.amp[0], 2.0);
    assert_eq!(p.disturbance.phase[2], 0.7);
}

#[test]
fn unknown_or_unindexed_plant_variables_are_refused() {
    let e = settings(&["plant.m=1"]).unwrap_err();
    assert!(e.contains("needs an index"), "{e}");
    let e = settings(&["plant.mass[1]=1"]).unwrap_err();
    assert!(e.contains("does not enter the certificate"), "{e}");
    let e = settings(&["plant.m[4]=1"]).unwrap_err();
    assert!(e.contains("bad index"), "{e}");
    let e = settings(&["plant.k_R=stiff"]).unwrap_err();
    assert!(e.contains("not a number"), "{e}");
}
