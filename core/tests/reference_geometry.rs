//! The reference keeps the data file's geometry: sampling every 25 ms never replaces the path
//! by chords. A path whose `dt` are all 1e-4 s (the whole-arm paper path) is re-timed so every
//! path point is a sample, with the exact delay; the paper paths (dt above the period, small
//! steps) are sampled as planned, within the tolerance of their polyline.

use motomini_dik::datafile::{self, PathPoint};
use motomini_dik::reference::{align_to_period, Reference, CHORD_TOLERANCE_M};
use nalgebra::Vector3;

fn config(name: &str) -> Vec<PathPoint> {
    datafile::read(format!("{}/../config/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// Largest distance (m) of any point of the sampled polyline (checked densely between
/// samples) from the data file's polyline.
fn deviation_from_polyline(r: &Reference, points: &[PathPoint]) -> f64 {
    let dist = |p: &Vector3<f64>| {
        points
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0].position_m, w[1].position_m);
                let ab = b - a;
                let t =
                    if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
                (p - (a + ab * t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut worst: f64 = 0.0;
    for w in r.samples().windows(2) {
        for j in 0..=10 {
            let p = w[0].position_m + (w[1].position_m - w[0].position_m) * (j as f64 / 10.0);
            worst = worst.max(dist(&p));
        }
    }
    worst
}

#[test]
fn dt_of_1e4_everywhere_is_re_timed_to_keep_every_point() {
    let planned = config("paper_path_whole_arm.txt");
    let fast: Vec<PathPoint> = planned.iter().map(|p| PathPoint { dt_s: 1e-4, ..p.clone() }).collect();
    let r = Reference::from_path(&fast, 0.025).unwrap();
    let d = r.chords_avoided().expect("re-timed");
    println!("{}", r.retiming_note().unwrap());
    assert!(d.max_m > 0.01, "the plain sampling is the start-goal chord: {d:?}");
    // Every path point is a sample, in order.
    let n = fast.len();
    assert_eq!(r.samples().len(), n);
    for (s, p) in r.samples().iter().zip(&fast) {
        assert!((s.position_m - p.position_m).norm() < 1e-12);
    }
    // The exact delay: each of the n - 1 moves takes one period instead of 1e-4 s.
    let expected_s = (n - 1) as f64 * (0.025 - 1e-4);
    assert!((r.delay_s() - expected_s).abs() < 1e-9, "{} vs {expected_s}", r.delay_s());
    assert!((r.planned_duration_s() - (n - 1) as f64 * 1e-4).abs() < 1e-12);
    assert!(deviation_from_polyline(&r, &fast) < 1e-12);
    // The note names the line and the delay.
    let note = r.retiming_note().unwrap();
    assert!(
        note.contains("re-timed so every path point is a sample")
            && note.contains(&format!("{:.3} s later", expected_s)),
        "{note}"
    );
}

#[test]
fn the_paper_paths_are_sampled_as_planned_within_the_tolerance() {
    for name in ["paper_path_modified.txt", "paper_path_traditional.txt", "paper_path_whole_arm.txt"] {
        let points = config(name);
        let r = Reference::from_path(&points, 0.025).unwrap();
        let d = r.chord_deviation(&points);
        let off = deviation_from_polyline(&r, &points);
        println!(
            "{name}: path points off the samples at most {:.4} mm (point {}), samples off the polyline {:.4} mm",
            d.max_m * 1e3,
            d.point_m,
            off * 1e3
        );
        assert!(r.chords_avoided().is_none(), "{name}: {:?}", r.chords_avoided());
        assert_eq!(r.delay_s(), 0.0);
        assert!(d.max_m <= CHORD_TOLERANCE_M);
        // A point off the samples by at most the tolerance: the sampled polyline stays that close.
        assert!(off <= CHORD_TOLERANCE_M + 1e-12, "{name}: {off}");
    }
}

#[test]
fn a_corner_between_samples_is_kept_and_a_straight_path_is_not_re_timed() {
    let pt = |x: f64, y: f64, dt_s: f64| PathPoint { position_m: Vector3::new(x, y, 0.2), rpy_rad: None, dt_s };
    // A 90 degree corner half way between two samples, 10 mm legs in 0.03 s each.
    let corner = [pt(0.2, 0.0, 0.0375), pt(0.21, 0.0, 0.0375), pt(0.21, 0.01, 0.0375)];
    let r = Reference::from_path(&corner, 0.025).unwrap();
    assert!(r.chords_avoided().is_some());
    assert!((r.delay_s() - 2.0 * (0.05 - 0.0375)).abs() < 1e-12);
    assert!(r.samples().iter().any(|s| (s.position_m - corner[1].position_m).norm() < 1e-12), "the corner is a sample");
    // Collinear points between samples cut nothing: no re-timing.
    let line = [pt(0.2, 0.0, 0.001), pt(0.201, 0.0, 0.001), pt(0.202, 0.0, 0.1), pt(0.3, 0.0, 0.1)];
    let r = Reference::from_path(&line, 0.025).unwrap();
    assert!(r.chords_avoided().is_none(), "{:?}", r.chords_avoided());
    // align_to_period: whole periods, at least one; the last dt kept.
    let a = align_to_period(&corner, 0.025);
    assert_eq!([a[0].dt_s, a[1].dt_s, a[2].dt_s], [0.05, 0.05, 0.0375]);
}
