//! Unit tests of the domain randomization.

use super::draw::uniform;
use super::*;
use rand::rngs::StdRng;
use rand::SeedableRng;

/// `middle` puts every range at its midpoint (the paper's delay 40–120 ms at 80 ms), keeps
/// the switches, and a draw from it gives exactly those values.
#[test]
fn the_middle_of_every_range_is_what_a_draw_from_it_gives() {
    let d = DrConfig::default();
    let m = d.middle();
    assert_eq!(m.action_delay_ms, [80.0, 80.0]);
    assert_eq!(m.kp_scale, [0.5 * (d.kp_scale[0] + d.kp_scale[1]); 2]);
    assert_eq!(
        m.box_mass_kg,
        [0.5 * (d.box_mass_kg[0] + d.box_mass_kg[1]); 2]
    );
    assert_eq!(
        (m.enabled, m.object_mass_enabled, m.foot_friction_enabled),
        (d.enabled, d.object_mass_enabled, d.foot_friction_enabled)
    );
    let v = serde_json::to_value(&m).unwrap();
    for (k, x) in v.as_object().unwrap() {
        if let Some(a) = x.as_array() {
            assert_eq!(a[0], a[1], "{k} is not collapsed");
        }
    }
    let mut rng = StdRng::seed_from_u64(3);
    assert_eq!(uniform(&mut rng, m.action_delay_ms), 80.0);
}

/// `middle_of` collapses the named ranges alone (hand values: the paper's delay 40–120 ms at
/// 80 ms, box mass 1–2 kg at 1.5 kg), keeps the rest, equals `middle` when it names every range,
/// and refuses a name that is not a range.
#[test]
fn the_middle_of_named_ranges_leaves_the_others_drawn() {
    let d = DrConfig::default();
    let m = d.middle_of(&["action_delay_ms", "box_mass_kg"]).unwrap();
    assert_eq!(m.action_delay_ms, [80.0, 80.0]);
    assert_eq!(m.box_mass_kg, [1.5, 1.5]);
    assert_eq!(m.kp_scale, d.kp_scale);
    assert_eq!(m.terrain_scale, d.terrain_scale);
    let all: Vec<&str> = d.ranges().iter().map(|(n, _)| *n).collect();
    assert_eq!(d.middle_of(&all).unwrap(), d.middle());
    for bad in ["enabled", "action_delay", "box_mass_kg "] {
        let e = d.middle_of(&[bad]).unwrap_err().to_string();
        assert!(e.contains(&format!("`{bad}`")), "{e}");
    }
}

#[test]
fn restitution_mapping_is_monotone_and_inverts() {
    assert_eq!(restitution_to_dampratio(0.0), None);
    let mut last = 1.0;
    for k in 1..=20 {
        let e = k as f64 * 0.01;
        let z = restitution_to_dampratio(e).unwrap();
        assert!(z < last && z > 0.0, "e {e}: ζ {z}");
        // Back: e = exp(−πζ/√(1−ζ²)).
        let back = (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
        assert!((back - e).abs() < 1e-12, "{back} vs {e}");
        last = z;
    }
    let z02 = restitution_to_dampratio(0.2).unwrap();
    assert!((z02 - 0.456).abs() < 1e-3, "{z02}");
}

#[test]
fn config_defaults_validate_and_bad_ranges_fail() {
    DrConfig::default().validate().unwrap();
    DrConfig::none().validate().unwrap();
    let bad = DrConfig {
        box_mass_kg: [2.0, 1.0],
        ..DrConfig::default()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("box_mass_kg"));
    let bad = DrConfig {
        object_restitution: [0.0, 1.0],
        ..DrConfig::default()
    };
    assert!(bad.validate().is_err());
    let bad = DrConfig {
        cart_scale: [0.0, 1.0],
        ..DrConfig::default()
    };
    assert!(bad.validate().is_err());
    let bad = DrConfig {
        cart_wheel_damping_nms: [-0.1, 1.0],
        ..DrConfig::default()
    };
    assert!(bad.validate().is_err());
    let ok = DrConfig {
        robot_com_offset_m: [-0.05, 0.0],
        ..DrConfig::default()
    };
    ok.validate().unwrap();
}

#[test]
fn push_is_horizontal_with_the_sampled_magnitude() {
    let mut rng = StdRng::seed_from_u64(3);
    let w = 350.0;
    let mut quadrants = [0usize; 4];
    for _ in 0..400 {
        let f = sample_push(&mut rng, [0.2, 0.5], w);
        assert_eq!(f[2], 0.0);
        let m = (f[0] * f[0] + f[1] * f[1]).sqrt();
        assert!((0.2 * w..=0.5 * w).contains(&m), "{m}");
        quadrants[(f[0] >= 0.0) as usize * 2 + (f[1] >= 0.0) as usize] += 1;
    }
    assert!(quadrants.iter().all(|&q| q > 60), "{quadrants:?}");
}

#[test]
fn uniform_with_empty_range_is_exact() {
    let mut rng = StdRng::seed_from_u64(1);
    for _ in 0..10 {
        assert_eq!(uniform(&mut rng, [1.0, 1.0]).to_bits(), 1.0f64.to_bits());
        let x = uniform(&mut rng, [0.3, 0.8]);
        assert!((0.3..0.8).contains(&x));
    }
}
