use super::*;
use rehab_core::walking::YawHold;

#[test]
fn a_file_sets_what_it_names_and_keeps_the_rest() {
    let s = Settings::from_toml(
        "[whole_body]\ntoe_off_rad = 0.04\n[whole_body.foot_damping]\ndouble_support_gain_rad_per_m_s = 5\n",
        "test",
    )
    .unwrap();
    let d = Settings::default();
    assert_eq!(s.whole_body.toe_off_rad, 0.04);
    assert_eq!(
        s.whole_body.foot_damping.double_support_gain_rad_per_m_s,
        5.0
    );
    // Neighbours keep the walk's defaults, not the group type's own.
    assert_eq!(
        s.whole_body.foot_damping.gain_rad_per_m_s,
        d.whole_body.foot_damping.gain_rad_per_m_s
    );
    assert_eq!(s.whole_body.wbc, d.whole_body.wbc);
    assert_eq!(
        s.differences(&d),
        vec![
            ("whole_body.toe_off_rad".to_string(), "0.04".to_string()),
            (
                "whole_body.foot_damping.double_support_gain_rad_per_m_s".to_string(),
                "5.0".to_string()
            ),
        ]
    );
}

#[test]
fn every_setting_round_trips_through_its_path() {
    let d = Settings::default();
    let reference = Settings::reference();
    assert!(reference.len() > 50, "{} settings", reference.len());
    for s in &reference {
        let mut changed = d;
        let value = match s.default.as_str() {
            "true" => "false".to_string(),
            "false" => "true".to_string(),
            // A count (an integer setting) takes an integer.
            text if s.choices.is_empty() && text.parse::<u64>().is_ok() => {
                format!("{}", text.parse::<u64>().unwrap() + 1)
            }
            text if s.choices.is_empty() => {
                let x: f64 = text
                    .parse()
                    .unwrap_or_else(|_| panic!("{}: {text}", s.path));
                let y = if x.is_finite() { x + 0.125 } else { 1.0 };
                format!("{y:?}")
            }
            text => s
                .choices
                .iter()
                .find(|c| format!("\"{c}\"") != text)
                .unwrap()
                .clone(),
        };
        changed.set(&format!("{}={value}", s.path)).unwrap();
        let diff = changed.differences(&d);
        assert_eq!(diff.len(), 1, "{}: {diff:?}", s.path);
        assert_eq!(diff[0].0, s.path);
        // The whole tree as TOML comes back the same.
        assert_eq!(
            Settings::from_toml(&changed.to_toml(), "t").unwrap(),
            changed
        );
    }
}

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let d = Settings::default();
    let cases: [(&str, fn(&SettingsError) -> bool); 8] = [
        (
            "whole_body.no_such=1",
            |e| matches!(e, SettingsError::UnknownSetting { known, .. } if known.iter().any(|k| k == "whole_body.toe_off_rad")),
        ),
        ("nowhere.toe_off_rad=1", |e| {
            matches!(e, SettingsError::UnknownSetting { .. })
        }),
        (
            "whole_body.toe_off_rad=true",
            |e| matches!(e, SettingsError::WrongType { expected, .. } if expected == "a number"),
        ),
        ("whole_body.anchor_at_handover=1", |e| {
            matches!(e, SettingsError::WrongType { .. })
        }),
        (
            "whole_body.yaw_hold=sometimes",
            |e| matches!(e, SettingsError::WrongType { expected, .. } if expected.contains("single_support")),
        ),
        ("whole_body.foot_damping=1", |e| {
            matches!(e, SettingsError::NotAGroup { .. })
        }),
        ("whole_body.toe_off_rad", |e| {
            matches!(e, SettingsError::NotAnAssignment { .. })
        }),
        ("whole_body.toe_off_rad=[1", |e| {
            matches!(e, SettingsError::Syntax { .. })
        }),
    ];
    for (text, is) in cases {
        let mut s = d;
        let e = s.set(text).unwrap_err();
        assert!(is(&e), "{text}: {e:?}");
        assert!(!e.to_string().is_empty());
        assert_eq!(s, d, "{text} changed the settings");
    }
    let mut s = d;
    let e = s
        .merge_toml(
            "[whole_body]\ntoe_off_rad = 0.01\ntoe_of_s = 1\n",
            "walk.toml",
        )
        .unwrap_err();
    assert!(
        matches!(&e, SettingsError::UnknownSetting { path, .. } if path == "whole_body.toe_of_s"),
        "{e:?}"
    );
    assert_eq!(s, d, "a refused file sets nothing, not even its good lines");
    let e = s.merge_toml("whole_body = 3", "walk.toml").unwrap_err();
    assert!(matches!(e, SettingsError::NotAGroup { .. }), "{e:?}");
    let e = Settings::load(std::path::Path::new("/nonexistent/walk.toml")).unwrap_err();
    assert!(matches!(e, SettingsError::Read { .. }), "{e:?}");
}

#[test]
fn choices_and_special_numbers_are_read() {
    let mut s = Settings::default();
    s.set("whole_body.yaw_hold=never").unwrap();
    assert_eq!(s.whole_body.yaw_hold, YawHold::Never);
    s.set("whole_body.yaw_hold=\"single_support\"").unwrap();
    assert_eq!(s.whole_body.yaw_hold, YawHold::SingleSupport);
    // TOML's inf and nan are numbers: whether a walk takes them is the
    // walk's check, not the tree's.
    s.set("whole_body.toe_off_s=nan").unwrap();
    assert!(s.whole_body.toe_off_s.is_nan());
}

#[test]
fn the_defaults_file_is_the_defaults_and_documents_every_setting() {
    let text = Settings::defaults_toml();
    assert_eq!(
        Settings::from_toml(&text, "defaults").unwrap(),
        Settings::default()
    );
    for s in Settings::reference() {
        let key = s.path.rsplit('.').next().unwrap();
        assert!(
            text.contains(&format!("\n{key} = ")),
            "{} not in the defaults",
            s.path
        );
        assert!(!s.doc.is_empty(), "{} has no doc", s.path);
    }
    assert!(text.contains("[whole_body.foot_damping]"));
    assert!(text.contains("[rad/(m s)]"));
}

#[test]
fn units_come_from_the_suffix() {
    assert_eq!(unit_of("gain_rad_per_m_s"), "rad/(m s)");
    assert_eq!(unit_of("foot_force_gain_m_per_n_s"), "m/(N s)");
    assert_eq!(unit_of("landing_search_m_s"), "m/s");
    assert_eq!(unit_of("toe_off_s"), "s");
    assert_eq!(unit_of("landing_load_n"), "N");
    assert_eq!(unit_of("swing_armature_kg_m2"), "kg m^2");
    assert_eq!(unit_of("com_admittance_gain"), "");
}
