//! Tests of the report plotting layer: files are produced with the expected size and
//! content, rendering is deterministic, bad input is an error and large series are fast.

use std::path::Path;

use heavyhaul_plot::{render, render_rgb, render_svg, Band, Error, Figure, Panel, Series, PALETTE};

fn demo_figure() -> Figure {
    let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.2).collect();
    let v: Vec<f64> = t.iter().map(|&x| 20.0 + 2.0 * (x / 15.0).sin()).collect();
    let r: Vec<f64> = t
        .iter()
        .map(|&x| 20.0 + 2.0 * (x / 15.0).sin() + 0.3)
        .collect();
    let lo: Vec<f64> = v.iter().map(|y| y - 0.5).collect();
    let hi: Vec<f64> = v.iter().map(|y| y + 0.5).collect();
    let gap: Vec<f64> = t.iter().map(|&x| 150.0 + 10.0 * (x / 30.0).cos()).collect();
    Figure::new("Platoon speed and gap", 2)
        .with_panel_size(500, 320)
        .with_panel(
            Panel::new("Lead train speed", "time t [s]", "speed v [m/s]")
                .with_band(Band::from_xy("tube +-0.5", &t, &lo, &hi).color(0))
                .with_series(Series::from_xy("Tube-MPC", &t, &v).color(0))
                .with_series(Series::from_xy("reference", &t, &r).dashed()),
        )
        .with_panel(
            Panel::new("Inter-train gap", "time t [s]", "gap d [m]")
                .with_series(Series::from_xy("gap 1-2", &t, &gap))
                .with_series(
                    Series::from_xy("minimum gap", &[0.0, 100.0], &[140.0, 140.0])
                        .dotted()
                        .width(1),
                ),
        )
}

/// Chunks of a PNG file as (type, data), checking the signature and every CRC.
fn png_chunks(bytes: &[u8]) -> Vec<([u8; 4], Vec<u8>)> {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let mut chunks = Vec::new();
    let mut at = 8;
    while at < bytes.len() {
        let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let kind: [u8; 4] = bytes[at + 4..at + 8].try_into().unwrap();
        let data = bytes[at + 8..at + 8 + len].to_vec();
        let crc = u32::from_be_bytes(bytes[at + 8 + len..at + 12 + len].try_into().unwrap());
        assert_eq!(
            crc,
            crc32(&bytes[at + 4..at + 8 + len]),
            "CRC of chunk {kind:?}"
        );
        chunks.push((kind, data));
        at += 12 + len;
    }
    chunks
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Contents of all `<text>` elements, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

fn pixel(buf: &[u8], w: u32, x: u32, y: u32) -> (u8, u8, u8) {
    let i = 3 * (y * w + x) as usize;
    (buf[i], buf[i + 1], buf[i + 2])
}

#[test]
fn two_panel_figure_renders_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let fig = demo_figure();
    let (png, svg) = render(&fig, &dir.path().join("speed.v2")).unwrap();
    assert_eq!(png, dir.path().join("speed.v2.png"));
    assert_eq!(svg, dir.path().join("speed.v2.svg"));

    let bytes = std::fs::read(&png).unwrap();
    let chunks = png_chunks(&bytes);
    let (kind, ihdr) = &chunks[0];
    assert_eq!(kind, b"IHDR");
    let width = u32::from_be_bytes(ihdr[0..4].try_into().unwrap());
    let height = u32::from_be_bytes(ihdr[4..8].try_into().unwrap());
    assert_eq!((width, height), (2 * 500, 320 + 40));
    assert_eq!((width, height), fig.pixel_size());
    assert_eq!(chunks.last().unwrap().0, *b"IEND");
    let idat: usize = chunks
        .iter()
        .filter(|c| &c.0 == b"IDAT")
        .map(|c| c.1.len())
        .sum();
    // A blank 1000x360 image compresses to about 1 kB; curves, shading and text need far more.
    assert!(idat > 20_000, "IDAT only {idat} bytes");

    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg width=\"1000\" height=\"360\""));
    let texts = svg_texts(&svg_text);
    for expected in [
        "Platoon speed and gap",
        "Lead train speed",
        "Inter-train gap",
        "time t [s]",
        "speed v [m/s]",
        "gap d [m]",
        "Tube-MPC",
        "reference",
        "tube +-0.5",
        "gap 1-2",
        "minimum gap",
    ] {
        assert!(
            texts.iter().any(|t| t == expected),
            "SVG lacks text {expected:?}: {texts:?}"
        );
    }
    assert_eq!(
        render_svg(&fig).unwrap(),
        svg_text,
        "render_svg matches the file"
    );
}

#[test]
fn raster_shows_text_lines_and_band() {
    let fig = demo_figure();
    let (buf, (w, h)) = render_rgb(&fig).unwrap();
    assert_eq!((w, h), fig.pixel_size());
    let mut colours: Vec<(u8, u8, u8)> = (0..w * h).map(|i| pixel(&buf, w, i % w, i / w)).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 100,
        "only {} distinct colours",
        colours.len()
    );

    // The title strip contains dark anti-aliased glyph pixels, i.e. the font works.
    let dark = (0..40)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let (r, g, b) = pixel(&buf, w, x, y);
            r < 90 && g < 90 && b < 90
        })
        .count();
    assert!(dark > 300, "title strip has only {dark} dark pixels");

    // First series colour drawn in the left panel, band tint (blue over white) as well.
    let c0 = PALETTE[0];
    let left = |f: &dyn Fn((u8, u8, u8)) -> bool| {
        (40..h)
            .flat_map(|y| (0..500).map(move |x| (x, y)))
            .filter(|&(x, y)| f(pixel(&buf, w, x, y)))
            .count()
    };
    assert!(left(&|p| p == c0) > 500, "series colour missing");
    assert!(
        left(&|(r, g, b)| b > 200 && r > 150 && r < 235 && g > r) > 2000,
        "band tint missing"
    );
}

#[test]
fn rendering_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let fig = demo_figure();
    let (png_a, svg_a) = render(&fig, &dir.path().join("a")).unwrap();
    let (png_b, svg_b) = render(&fig, &dir.path().join("b")).unwrap();
    assert_eq!(std::fs::read(png_a).unwrap(), std::fs::read(png_b).unwrap());
    assert_eq!(std::fs::read(svg_a).unwrap(), std::fs::read(svg_b).unwrap());
    assert_eq!(render_rgb(&fig).unwrap(), render_rgb(&fig).unwrap());
}

#[test]
fn empty_or_non_finite_data_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("bad");
    let ok_series = || Series::line("ok", vec![(0.0, 1.0), (1.0, 2.0)]);
    let ok_panel = || Panel::new("p", "x [s]", "y [m]").with_series(ok_series());
    let nan = f64::NAN;
    let cases: Vec<(&str, Figure)> = vec![
        ("no panels", Figure::new("t", 1)),
        (
            "empty panel",
            Figure::new("t", 1).with_panel(Panel::new("p", "x", "y")),
        ),
        (
            "series without points",
            Figure::new("t", 1)
                .with_panel(Panel::new("p", "x", "y").with_series(Series::line("s", vec![]))),
        ),
        (
            "all NaN",
            Figure::new("t", 1).with_panel(Panel::new("p", "x", "y").with_series(Series::line(
                "s",
                vec![(nan, nan), (1.0, nan), (f64::INFINITY, 2.0)],
            ))),
        ),
        (
            "all-NaN band",
            Figure::new("t", 1).with_panel(Panel::new("p", "x", "y").with_band(Band::from_xy(
                "b",
                &[0.0, 1.0],
                &[nan, nan],
                &[1.0, 1.0],
            ))),
        ),
        (
            "band length mismatch",
            Figure::new("t", 1).with_panel(ok_panel().with_band(Band::new(
                "b",
                vec![(0.0, 0.0)],
                vec![],
            ))),
        ),
        (
            "inverted x range",
            Figure::new("t", 1).with_panel(ok_panel().with_x_range(2.0, 1.0)),
        ),
        (
            "NaN y range",
            Figure::new("t", 1).with_panel(ok_panel().with_y_range(nan, 1.0)),
        ),
        ("zero columns", Figure::new("t", 0).with_panel(ok_panel())),
        (
            "tiny panels",
            Figure::new("t", 1)
                .with_panel(ok_panel())
                .with_panel_size(10, 10),
        ),
    ];
    for (what, fig) in cases {
        assert!(render(&fig, &stem).is_err(), "{what}: expected an error");
        assert!(
            render_svg(&fig).is_err(),
            "{what}: expected an error from render_svg"
        );
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no files written for bad input"
    );

    // Errors say which panel is at fault, and why.
    let fig = Figure::new("t", 1)
        .with_panel(ok_panel())
        .with_panel(Panel::new("second", "x", "y"));
    let err = render_svg(&fig).unwrap_err();
    assert!(
        matches!(&err, Error::Panel { panel: 2, title, .. } if title == "second"),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        "panel 2 (\"second\"): panel has no series and no bands"
    );

    // I/O failure is an error too.
    let fig = Figure::new("t", 1).with_panel(ok_panel());
    let err = render(&fig, Path::new("/nonexistent-dir/for/sure/plot")).unwrap_err();
    assert!(matches!(err, Error::Write { .. }), "{err:?}");

    // Partly non-finite, constant and single-point data are fine.
    let fig = Figure::new("", 3)
        .with_panel(Panel::new("gaps", "x", "y").with_series(Series::line(
            "s",
            vec![
                (0.0, 1.0),
                (nan, 5.0),
                (2.0, 3.0),
                (3.0, f64::INFINITY),
                (4.0, 2.0),
                (5.0, 2.5),
            ],
        )))
        .with_panel(
            Panel::new("constant", "x", "y")
                .with_series(Series::line("c", vec![(1.0, 7.0), (1.0, 7.0)])),
        )
        .with_panel(Panel::new("point", "x", "y").with_series(Series::line("p", vec![(0.0, 0.0)])));
    render(&fig, &stem).unwrap();
}

#[test]
fn downsampling_keeps_a_single_spike() {
    let mut pts: Vec<(f64, f64)> = (0..100_000).map(|i| (i as f64 * 0.01, 0.0)).collect();
    pts[61_803].1 = 1.0;
    let fig = Figure::new("", 1)
        .with_panel(Panel::new("spike", "t [s]", "y [-]").with_series(Series::line("", pts)));
    let (buf, (w, h)) = render_rgb(&fig).unwrap();
    // The flat line sits at the bottom; anything in the series colour in the top half of the
    // image can only be the spike.
    let c0 = PALETTE[0];
    let spike = (0..h / 2)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| pixel(&buf, w, x, y) == c0)
        .count();
    assert!(spike > 20, "spike lost ({spike} pixels)");
}

#[test]
fn four_panels_of_20000_points_render() {
    let dir = tempfile::tempdir().unwrap();
    let n = 20_000;
    let mut fig = Figure::new("4 x 20000 points", 2);
    for k in 0..4 {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.05).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&x| (x / 40.0 + k as f64).sin() + 0.1 * (x * 7.0).sin())
            .collect();
        let lo: Vec<f64> = y.iter().map(|v| v - 0.2).collect();
        let hi: Vec<f64> = y.iter().map(|v| v + 0.2).collect();
        fig = fig.with_panel(
            Panel::new(format!("train {k}"), "time t [s]", "speed error [m/s]")
                .with_band(Band::from_xy("tube", &t, &lo, &hi))
                .with_series(Series::from_xy("error", &t, &y))
                .with_series(Series::from_xy("shifted", &t, &lo).dashed()),
        );
    }
    // Speed is measured by `heavyhaul bench`/the reproduce timing, not here.
    let (png, svg) = render(&fig, &dir.path().join("big")).unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() > 20_000);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("train 3"));
}
