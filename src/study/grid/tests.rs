use super::*;

#[test]
fn axes_seeds_and_speeds_parse_as_documented() {
    let a = Axis::parse("damper.slopes[0]=800:2400:5").unwrap();
    assert_eq!(a.path, "damper.slopes[0]");
    assert_eq!(a.values, [800.0, 1200.0, 1600.0, 2000.0, 2400.0]);
    assert_eq!(
        Axis::parse("body.mass = 250,300").unwrap().values,
        [250.0, 300.0]
    );
    assert_eq!(Axis::parse("x=3:9:1").unwrap().values, [3.0]);
    for bad in ["x", "=1,2", "x=1:2", "x=1:2:0", "x=a,b", "x=1:2:x", "x=inf"] {
        let e = Axis::parse(bad).unwrap_err().to_string();
        assert!(e.contains("grid"), "{bad}: {e}");
    }
    assert_eq!(parse_seeds("3..6", "seeds").unwrap(), [3, 4, 5, 6]);
    assert_eq!(parse_seeds("7", "seeds").unwrap(), [7]);
    assert_eq!(parse_seeds("9,2", "seeds").unwrap(), [9, 2]);
    for bad in ["6..3", "-1", "1,1", "0..20000", "x"] {
        assert!(parse_seeds(bad, "seeds").is_err(), "{bad}");
    }
    assert_eq!(parse_speeds("10, 20").unwrap(), [10.0, 20.0]);
    assert!(parse_speeds("10,x").is_err());
}

#[test]
fn points_run_the_speed_fastest_and_the_first_axis_slowest() {
    let s = RideStudy {
        spec: crate::model::vehicle::presets::quarter_car_stops(),
        ride: RideRequest::default(),
        axes: vec![
            Axis {
                path: "a".into(),
                values: vec![1.0, 2.0],
            },
            Axis {
                path: "b".into(),
                values: vec![10.0, 20.0, 30.0],
            },
        ],
        speeds: vec![5.0, 6.0],
        seeds: vec![1],
        right_seeds: None,
    };
    assert_eq!(s.len(), 12);
    assert_eq!(s.point(0), (vec![1.0, 10.0], 5.0));
    assert_eq!(s.point(1), (vec![1.0, 10.0], 6.0));
    assert_eq!(s.point(2), (vec![1.0, 20.0], 5.0));
    assert_eq!(s.point(11), (vec![2.0, 30.0], 6.0));
}

#[test]
fn the_standard_deviation_is_the_sample_one() {
    let (m, s) = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
    assert_eq!(m, 5.0);
    // sum of squares 32, over n - 1 = 7
    assert!((s - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
    assert!(mean_std(&[3.0]).1.is_nan());
}
