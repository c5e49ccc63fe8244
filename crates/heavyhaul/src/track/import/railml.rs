//! railML 2.x track elements. Sources: railML 2 wiki (wiki2.railml.org, IS:speedChange: "the
//! maximum allowed speed is given in km/h", `"end"` and 999.9; IS:radiusChange) and the 2.3
//! schema documentation (`pos` rail:tLengthM, `dir` rail:tStrictDirection up/down on
//! speedChange, `radius` rail:tRadiusM "in \[m\]"). The pages we could read did not show the unit
//! of `slope`; ‰ is the railML 2 convention (as in railML 3's `gradient` "in per mille") and is
//! an assumption here, guarded by the ±60 ‰ check.
//! - `<trackBegin pos>` and `<trackEnd pos>` (m) bound the track; positions are `pos`, metres
//!   from the track's begin; `absPos` (the line's mileage) is not used.
//! - `<gradientChange pos slope>`: `slope` in ‰ (positive rising in the track's direction),
//!   valid from `pos` to the next change.
//! - `<speedChange pos vMax>`: `vMax` in km/h; `"end"` (railML 2.3+) or the pre-2.3 virtual
//!   value 999.9 ends a temporary restriction: the limit before it applies again.
//!   Changes that name a train type (`profileRef`, `trainCategory`, `etcsTrainCategory`) are
//!   used only when the track has no general ones.
//! - `<radiusChange pos radius>`: radius in m, signed by the curve's side; 0 is straight.
//! - `dir`: we convert the track's own direction ("up", increasing `pos`): elements with
//!   `dir="down"` are skipped, `up`, `both`, `unknown`, `none` or no `dir` are used.
//!
//! Before the first change of a kind the track is assumed level, straight or at the default
//! limit (the report says so). The first `<track>` with such elements is converted.

use super::{RawLine, Steps};
use crate::error::{Error, InputError, Location, Result};
use crate::track::load::{MAX_GRADIENT_PERMILLE, MIN_CURVE_RADIUS_M};
use crate::track::DEFAULT_SPEED_LIMIT_KMH;
use roxmltree::{Document, Node};
use std::path::Path;

/// The pre-2.3 "end of restriction" speed, km/h (railML 2 wiki, IS:speedChange).
const VIRTUAL_END_KMH: f64 = 999.9;

/// Reads a railML 2 file.
pub fn read(bytes: &[u8], origin: &Path) -> Result<RawLine> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| InputError::new(origin, Location::File, "", format!("not UTF-8 text: {e}")))?;
    let doc = Document::parse(text).map_err(|e| {
        let line = e.pos().row as usize;
        InputError::new(
            origin,
            Location::Line(line),
            "",
            format!("malformed XML: {e}"),
        )
    })?;
    let x = Xml { origin, doc: &doc };
    let tracks: Vec<Node> = doc.descendants().filter(|n| is(n, "track")).collect();
    let has_elements = |t: &Node| {
        t.descendants()
            .any(|n| is(&n, "gradientChange") || is(&n, "speedChange") || is(&n, "radiusChange"))
    };
    let Some(track) = tracks.iter().copied().find(has_elements) else {
        let message = "no <track> with <gradientChange>, <speedChange> or <radiusChange> elements";
        return Err(InputError::new(origin, Location::File, "", message).into());
    };
    let mut notes = vec![format!(
        "railML track `{}`",
        track.attribute("id").unwrap_or("?")
    )];
    if tracks.len() > 1 {
        notes.push(format!(
            "the file has {} tracks: converted the first with track elements",
            tracks.len()
        ));
    }
    let (start_m, end_m) = x.extent(track)?;
    let gradients = x.changes(track, "gradientChange", start_m, end_m, &mut notes)?;
    let mut gradient_permille = Vec::with_capacity(gradients.len());
    for n in gradients {
        let g = x.number(n, "slope", "‰")?;
        if g.abs() > MAX_GRADIENT_PERMILLE {
            return Err(x.err(
                n,
                "slope",
                g,
                format!("must lie in ±{MAX_GRADIENT_PERMILLE} ‰ (per mille)"),
            ));
        }
        gradient_permille.push((x.pos(n)?, g));
    }
    let radii = x.changes(track, "radiusChange", start_m, end_m, &mut notes)?;
    let mut curve_radius_m = Vec::with_capacity(radii.len());
    for n in radii {
        let r = x.number(n, "radius", "m")?.abs();
        if r != 0.0 && r < MIN_CURVE_RADIUS_M {
            return Err(x.err(
                n,
                "radius",
                r,
                format!("must be 0 (straight) or at least {MIN_CURVE_RADIUS_M} m"),
            ));
        }
        curve_radius_m.push((x.pos(n)?, (r != 0.0).then_some(r)));
    }
    let speed_limit_kmh = x.speed_limits(track, start_m, end_m, &mut notes)?;
    Ok(RawLine {
        start_m,
        end_m,
        gradient_permille: from_start(
            gradient_permille,
            start_m,
            0.0,
            "gradient: level (0 ‰)",
            &mut notes,
        ),
        curve_radius_m: from_start(curve_radius_m, start_m, None, "curve: straight", &mut notes),
        speed_limit_kmh: from_start(
            speed_limit_kmh,
            start_m,
            DEFAULT_SPEED_LIMIT_KMH,
            "speed limit: 80 km/h (docs/method.md §3.4)",
            &mut notes,
        ),
        notes,
        smoothing_m: None,
    })
}

/// Whether a node is the element `name` in any namespace (railML 2 versions differ in theirs).
fn is(n: &Node, name: &str) -> bool {
    n.is_element() && n.tag_name().name() == name
}

/// Steps that begin at `start_m`, assuming `default` before the first change.
fn from_start<T: Copy>(
    mut steps: Steps<T>,
    start_m: f64,
    default: T,
    what: &str,
    notes: &mut Vec<String>,
) -> Steps<T> {
    if steps.first().is_none_or(|s| s.0 > start_m) {
        let before = steps.first().map_or("on the whole track".to_string(), |s| {
            format!("before {:.1} m", s.0)
        });
        notes.push(format!(
            "no change at the track's begin: {what} assumed {before}"
        ));
        steps.insert(0, (start_m, default));
    }
    steps
}

struct Xml<'a, 'input> {
    origin: &'a Path,
    doc: &'a Document<'input>,
}

impl Xml<'_, '_> {
    fn line(&self, n: Node) -> usize {
        self.doc.text_pos_at(n.range().start).row as usize
    }

    fn err(&self, n: Node, attr: &str, value: impl ToString, message: impl Into<String>) -> Error {
        let id = n
            .attribute("id")
            .map_or(String::new(), |id| format!(" id=\"{id}\""));
        let what = format!(
            "<{}{id}> attribute `{attr}` {}",
            n.tag_name().name(),
            message.into()
        );
        InputError::new(
            self.origin,
            Location::Line(self.line(n)),
            value.to_string(),
            what,
        )
        .into()
    }

    /// A required numeric attribute.
    fn number(&self, n: Node, attr: &str, unit: &str) -> Result<f64> {
        let Some(text) = n.attribute(attr) else {
            return Err(self.err(
                n,
                attr,
                "",
                format!("is missing: a number in {unit} is required"),
            ));
        };
        match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.err(n, attr, text, format!("must be a number in {unit}"))),
        }
    }

    fn pos(&self, n: Node) -> Result<f64> {
        self.number(n, "pos", "m")
    }

    /// The track's `trackBegin` and `trackEnd` positions.
    fn extent(&self, track: Node) -> Result<(f64, f64)> {
        let find = |name: &str| track.descendants().find(|n| is(n, name));
        let (Some(b), Some(e)) = (find("trackBegin"), find("trackEnd")) else {
            let message =
                "the <track> needs <trackTopology> with <trackBegin pos> and <trackEnd pos>";
            return Err(InputError::new(
                self.origin,
                Location::Line(self.line(track)),
                "",
                message,
            )
            .into());
        };
        let (start, end) = (self.pos(b)?, self.pos(e)?);
        if end <= start {
            return Err(self.err(
                e,
                "pos",
                end,
                format!("must lie after <trackBegin pos=\"{start}\">"),
            ));
        }
        Ok((start, end))
    }

    /// The track's elements `name` in the track's direction, ordered by `pos`, on the track.
    fn changes<'b>(
        &self,
        track: Node<'b, 'b>,
        name: &str,
        start: f64,
        end: f64,
        notes: &mut Vec<String>,
    ) -> Result<Vec<Node<'b, 'b>>> {
        let all: Vec<Node> = track.descendants().filter(|n| is(n, name)).collect();
        let mut used = Vec::with_capacity(all.len());
        for n in &all {
            let x = self.pos(*n)?;
            if !(start..=end).contains(&x) {
                return Err(self.err(
                    *n,
                    "pos",
                    x,
                    format!("must lie on the track, [{start}, {end}] m"),
                ));
            }
            if n.attribute("dir") != Some("down") {
                used.push((x, *n));
            }
        }
        if used.len() < all.len() {
            notes.push(format!(
                "{} <{name}> with dir=\"down\" skipped (the other running direction)",
                all.len() - used.len()
            ));
        }
        used.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(used.into_iter().map(|(_, n)| n).collect())
    }

    /// Speed limit steps, with "end" of a temporary restriction restoring the limit before it.
    fn speed_limits(
        &self,
        track: Node,
        start: f64,
        end: f64,
        notes: &mut Vec<String>,
    ) -> Result<Steps<f64>> {
        let all = self.changes(track, "speedChange", start, end, notes)?;
        let specific = |n: &Node| {
            ["profileRef", "trainCategory", "etcsTrainCategory"]
                .iter()
                .any(|a| n.attribute(*a).is_some())
        };
        let general: Vec<Node> = all.iter().copied().filter(|n| !specific(n)).collect();
        let chosen = if general.is_empty() {
            all.clone()
        } else {
            general
        };
        if chosen.len() < all.len() {
            notes.push(format!(
                "{} train-type-specific <speedChange> skipped (the general limits used)",
                all.len() - chosen.len()
            ));
        } else if !all.is_empty() && all.iter().all(specific) {
            notes.push("all <speedChange> name a train type: used them all as one profile".into());
        }
        let mut steps: Steps<f64> = Vec::with_capacity(chosen.len());
        for n in chosen {
            let x = self.pos(n)?;
            let text = n.attribute("vMax").unwrap_or("").trim();
            let restore = || {
                steps
                    .iter()
                    .rev()
                    .nth(1)
                    .map_or(DEFAULT_SPEED_LIMIT_KMH, |s| s.1)
            };
            let v = match text {
                "end" => restore(),
                _ => match self.number(n, "vMax", "km/h")? {
                    v if v == VIRTUAL_END_KMH => restore(),
                    v if v > 0.0 && v <= 400.0 => v,
                    v => {
                        return Err(self.err(
                            n,
                            "vMax",
                            v,
                            "must lie in (0, 400] km/h, or be \"end\"",
                        ))
                    }
                },
            };
            steps.push((x, v));
        }
        Ok(steps)
    }
}
