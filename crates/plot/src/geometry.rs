//! Data-space geometry, independent of any backend: finite runs, automatic ranges, clipping
//! to the axes and per-pixel-column downsampling.
//!
//! Clipping happens here because plotters clamps out-of-range coordinates to the frame,
//! which would draw false lines along the border; downsampling because 10⁵-point series
//! would otherwise be slow to draw and to write as SVG.

/// A data point (x, y).
pub(crate) type Pt = (f64, f64);
/// A band sample: (x, lower, upper).
pub(crate) type BandPt = (f64, f64, f64);

/// Fraction of the data span added on each side of automatic axis ranges.
const PAD_FRACTION: f64 = 0.05;

pub(crate) fn finite(p: &Pt) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

pub(crate) fn finite3(p: &BandPt) -> bool {
    p.0.is_finite() && p.1.is_finite() && p.2.is_finite()
}

/// A fixed axis range, if finite and increasing.
pub(crate) fn check_range((lo, hi): (f64, f64), what: &str) -> Result<(f64, f64), String> {
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok((lo, hi))
    } else {
        Err(format!("{what} ({lo}, {hi}) must be finite with lo < hi"))
    }
}

/// Min/max of finite values plus padding; constant data gets a symmetric ±10 % (±1 at zero)
/// window so it still has a visible, labelled axis. `None` if there are no values.
pub(crate) fn auto_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold(None, |acc: Option<(f64, f64)>, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })?;
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    let (lo, hi) = if span <= scale * 1e-12 {
        let mid = 0.5 * (lo + hi);
        let pad = if mid == 0.0 { 1.0 } else { mid.abs() * 0.1 };
        (mid - pad, mid + pad)
    } else {
        (lo - span * PAD_FRACTION, hi + span * PAD_FRACTION)
    };
    // Spans near f64::MAX overflow; fall back to the unpadded limits.
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Some((lo, hi))
    } else {
        Some((lo.max(f64::MIN), hi.min(f64::MAX))).filter(|(a, b)| a < b)
    }
}

/// Splits a point list into maximal runs of points accepted by `ok`.
pub(crate) fn split_finite<P: Copy>(points: &[P], ok: impl Fn(&P) -> bool) -> Vec<Vec<P>> {
    points
        .split(|p| !ok(p))
        .filter(|r| !r.is_empty())
        .map(|r| r.to_vec())
        .collect()
}

/// Liang–Barsky: parameter interval of segment a→b inside the rectangle, if any.
pub(crate) fn clip_t(a: Pt, b: Pt, x: (f64, f64), y: (f64, f64)) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    Some((t0, t1))
}

/// Generic run clipper: keeps the parts of a polyline inside the view, splitting where it
/// leaves and re-enters, with exact boundary points interpolated.
fn clip_runs<P: Copy>(
    pts: &[P],
    inside: impl Fn(&P) -> bool,
    t_range: impl Fn(&P, &P) -> Option<(f64, f64)>,
    lerp: impl Fn(&P, &P, f64) -> P,
) -> Vec<Vec<P>> {
    if pts.len() == 1 {
        return if inside(&pts[0]) {
            vec![pts.to_vec()]
        } else {
            Vec::new()
        };
    }
    let mut runs = Vec::new();
    let mut cur: Vec<P> = Vec::new();
    for w in pts.windows(2) {
        match t_range(&w[0], &w[1]) {
            None => {
                if !cur.is_empty() {
                    runs.push(std::mem::take(&mut cur));
                }
            }
            Some((t0, t1)) => {
                if t0 > 0.0 || cur.is_empty() {
                    if !cur.is_empty() {
                        runs.push(std::mem::take(&mut cur));
                    }
                    cur.push(if t0 > 0.0 {
                        lerp(&w[0], &w[1], t0)
                    } else {
                        w[0]
                    });
                }
                cur.push(if t1 < 1.0 {
                    lerp(&w[0], &w[1], t1)
                } else {
                    w[1]
                });
                if t1 < 1.0 {
                    runs.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

pub(crate) fn clip_polyline(pts: &[Pt], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<Pt>> {
    clip_runs(
        pts,
        |p| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1,
        |a, b| clip_t(*a, *b, x, y),
        |a, b, t| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t),
    )
}

/// Bands are clipped in x by interpolation and then clamped in y, which is exact for the
/// area between two curves intersected with a horizontal strip.
pub(crate) fn clip_band(pts: &[BandPt], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<BandPt>> {
    let runs = clip_runs(
        pts,
        |p| p.0 >= x.0 && p.0 <= x.1,
        |a, b| clip_t((a.0, 0.0), (b.0, 0.0), x, (-1.0, 1.0)),
        |a, b, t| {
            (
                a.0 + (b.0 - a.0) * t,
                a.1 + (b.1 - a.1) * t,
                a.2 + (b.2 - a.2) * t,
            )
        },
    );
    runs.into_iter()
        .map(|r| {
            r.into_iter()
                .map(|(px, lo, hi)| (px, lo.clamp(y.0, y.1), hi.clamp(y.0, y.1)))
                .collect()
        })
        .collect()
}

pub(crate) fn is_x_sorted<P>(pts: &[P], x: impl Fn(&P) -> f64) -> bool {
    pts.windows(2).all(|w| x(&w[0]) <= x(&w[1]))
}

/// M4 downsampling: for x-sorted data, keep the first, lowest, highest and last point of
/// each pixel column (in original order), which is visually lossless for a line plot.
/// Unsorted data (e.g. phase portraits) is reduced per index chunk, keeping the x and y
/// extremes. Short series are returned unchanged.
pub(crate) fn downsample(pts: &[Pt], x: (f64, f64), buckets: usize) -> Vec<Pt> {
    let buckets = buckets.max(1);
    if pts.len() <= 4 * buckets {
        return pts.to_vec();
    }
    let mut out = Vec::with_capacity(6 * buckets + 6);
    let mut emit = |chunk: &[Pt], with_x: bool| {
        let mut idx = [0, 0, 0, 0, 0, chunk.len() - 1];
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[idx[1]].1 {
                idx[1] = i;
            }
            if p.1 > chunk[idx[2]].1 {
                idx[2] = i;
            }
            if with_x && p.0 < chunk[idx[3]].0 {
                idx[3] = i;
            }
            if with_x && p.0 > chunk[idx[4]].0 {
                idx[4] = i;
            }
        }
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    };
    if is_x_sorted(pts, |p| p.0) {
        let bucket = column_fn(x, buckets);
        let mut start = 0;
        while start < pts.len() {
            let b = bucket(pts[start].0);
            let mut end = start + 1;
            while end < pts.len() && bucket(pts[end].0) == b {
                end += 1;
            }
            emit(&pts[start..end], false);
            start = end;
        }
    } else {
        for chunk in pts.chunks(pts.len().div_ceil(2 * buckets)) {
            emit(chunk, true);
        }
    }
    out
}

/// Pixel column of an x value, for bucketing.
fn column_fn(x: (f64, f64), buckets: usize) -> impl Fn(f64) -> usize {
    let scale = buckets as f64 / (x.1 - x.0);
    move |v: f64| (((v - x.0) * scale).floor().max(0.0) as usize).min(buckets - 1)
}

/// Band envelope per pixel column: lowest lower and highest upper value, at the column's
/// first and last x, so the shaded area never shrinks. Unsorted bands are left alone.
pub(crate) fn downsample_band(pts: &[BandPt], x: (f64, f64), buckets: usize) -> Vec<BandPt> {
    let buckets = buckets.max(1);
    if pts.len() <= 4 * buckets || !is_x_sorted(pts, |p| p.0) {
        return pts.to_vec();
    }
    let bucket = column_fn(x, buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut start = 0;
    while start < pts.len() {
        let b = bucket(pts[start].0);
        let mut end = start;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        while end < pts.len() && bucket(pts[end].0) == b {
            lo = lo.min(pts[end].1);
            hi = hi.max(pts[end].2);
            end += 1;
        }
        out.push((pts[start].0, lo, hi));
        if end - 1 > start {
            out.push((pts[end - 1].0, lo, hi));
        }
        start = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn m4_keeps_peaks_and_bounds_size() {
        let mut pts: Vec<Pt> = (0..100_000).map(|i| (i as f64, 0.0)).collect();
        pts[54_321].1 = 10.0;
        pts[7].1 = -3.0;
        let out = downsample(&pts, (0.0, 100_000.0), 500);
        assert!(out.len() <= 4 * 500);
        assert!(out.contains(&(54_321.0, 10.0)));
        assert!(out.contains(&(7.0, -3.0)));
        assert_eq!(out.first(), pts.first());
        assert_eq!(out.last(), pts.last());
        assert!(is_x_sorted(&out, |p| p.0));
    }

    #[test]
    fn m4_unsorted_keeps_extremes() {
        let pts: Vec<Pt> = (0..50_000)
            .map(|i| {
                let t = i as f64 * 0.001;
                (t.cos() * (1.0 + t), t.sin() * (1.0 + t))
            })
            .collect();
        let out = downsample(&pts, (-60.0, 60.0), 300);
        assert!(out.len() <= 6 * 600 + 6);
        let max_y = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!(out.iter().any(|p| p.1 == max_y));
    }

    #[test]
    fn clipping_splits_and_interpolates() {
        let pts = [(0.0, 0.0), (2.0, 2.0), (4.0, 0.0), (6.0, 2.0)];
        let runs = clip_polyline(&pts, (0.0, 6.0), (0.0, 1.0));
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], vec![(0.0, 0.0), (1.0, 1.0)]);
        assert_eq!(runs[1], vec![(3.0, 1.0), (4.0, 0.0), (5.0, 1.0)]);
        assert!(clip_polyline(&[(10.0, 10.0), (11.0, 11.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
    }

    #[test]
    fn auto_range_pads_and_handles_constants() {
        assert_eq!(auto_range([1.0, 3.0].into_iter()), Some((0.9, 3.1)));
        assert_eq!(auto_range([0.0, 0.0].into_iter()), Some((-1.0, 1.0)));
        let (lo, hi) = auto_range([5.0, f64::NAN].into_iter()).unwrap();
        assert!(lo < 5.0 && hi > 5.0);
        assert_eq!(auto_range([f64::NAN, f64::INFINITY].into_iter()), None);
    }
}
