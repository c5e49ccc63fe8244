//! The checks' tool: one key at a time, the typed value is range-checked (and reset to its
//! default when wrong, so later cross-field checks see what today's defaults give), or, when
//! the file's value was refused by serde ([`Shape`]), the file's value is described with what the
//! key allows. Each section's unknown keys are reported when the section is finished, with a
//! "did you mean". Errors come out in check order, whatever pass found them.

use super::shape::Shape;
use crate::adhesion::RailCondition;
use crate::error::InputError;
use crate::text::did_you_mean;
use std::path::Path;
use toml::{Table, Value};

/// Collects the errors of one scenario.
pub(super) struct Checker<'a> {
    pub file: &'a Path,
    /// The file's table and its first pass; `None` for a configuration built in code.
    raw: Option<(&'a Table, &'a Shape)>,
    pub errors: Vec<InputError>,
}

/// One section being checked: its dotted path and, when read from a file, its table there.
pub(super) struct Sec<'a> {
    path: String,
    table: Option<&'a Table>,
}

pub(super) fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

/// A number key: name, the value, its default, the allowed range and the unit.
pub(super) type Rule<'v> = (&'static str, &'v mut f64, f64, (f64, f64), &'static str);

/// A word of the file that selects a variant; `NAMES` in the order messages list them.
pub(super) trait Choice: Copy {
    const NAMES: &'static [&'static str];
}

impl Choice for RailCondition {
    const NAMES: &'static [&'static str] = &["dry", "wet", "snow"];
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl<'a> Sec<'a> {
    /// A sub-section to report against, without reading the file's table.
    pub fn detached(&self, key: &str) -> Sec<'a> {
        Sec {
            path: self.key_path(key),
            table: None,
        }
    }

    pub fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }
}

impl<'a> Checker<'a> {
    pub fn new(file: &'a Path, raw: Option<(&'a Table, &'a Shape)>) -> Self {
        Checker {
            file,
            raw,
            errors: Vec::new(),
        }
    }

    pub fn root(&self) -> Sec<'a> {
        Sec {
            path: String::new(),
            table: self.raw.map(|r| r.0),
        }
    }

    /// Whether the checks read a file (then missing required keys are errors).
    pub fn reads_file(&self) -> bool {
        self.raw.is_some()
    }

    pub fn error(
        &mut self,
        sec: &Sec,
        key: &str,
        value: impl std::fmt::Display,
        message: impl Into<String>,
    ) {
        let e = InputError::key(self.file, sec.key_path(key), value, message);
        self.errors.push(e);
    }

    /// The file's value of a key, if the file has it.
    pub fn raw(&self, sec: &Sec<'a>, key: &str) -> Option<&'a Value> {
        sec.table.and_then(|t| t.get(key))
    }

    /// The file's value of a key when serde refused it.
    pub fn refused(&self, sec: &Sec<'a>, key: &str) -> Option<&'a Value> {
        let (_, shape) = self.raw?;
        let v = self.raw(sec, key)?;
        shape.rejected.contains(&sec.key_path(key)).then_some(v)
    }

    /// A sub-section (absent or refused: its defaults apply).
    pub fn section(&mut self, parent: &Sec<'a>, key: &str) -> Sec<'a> {
        let mut table = None;
        if let Some(v) = self.refused(parent, key) {
            self.error(parent, key, describe(v), "must be a table ([section])");
        } else if let Some(Value::Table(t)) = self.raw(parent, key) {
            table = Some(t);
        }
        Sec {
            path: parent.key_path(key),
            table,
        }
    }

    /// Reports the section's unknown keys.
    pub fn finish(&mut self, sec: &Sec<'a>) {
        let Some((_, shape)) = self.raw else { return };
        if sec.table.is_none() {
            return;
        }
        let Some(unknown) = shape.unknown.get(&sec.path) else {
            return;
        };
        let allowed: Vec<&str> = shape.allowed[&sec.path]
            .iter()
            .map(String::as_str)
            .collect();
        for (k, v) in unknown {
            let message = format!(
                "unknown key{}; allowed here: {}",
                did_you_mean(k, &allowed),
                allowed.join(", ")
            );
            self.error(sec, k, describe(v), message);
        }
    }

    /// A number in `[lo, hi]`; reset to `default` when not.
    pub fn number(
        &mut self,
        sec: &Sec<'a>,
        key: &str,
        value: &mut f64,
        default: f64,
        (lo, hi): (f64, f64),
        unit: &str,
    ) {
        if let Some(v) = self.refused(sec, key) {
            self.error(sec, key, describe(v), format!("must be a number ({unit})"));
        } else if !(value.is_finite() && *value >= lo && *value <= hi) {
            self.error(sec, key, *value, format!("must lie in [{lo}, {hi}] {unit}"));
        } else {
            return;
        }
        *value = default;
    }

    /// [`Checker::number`] for each rule, in order.
    pub fn number_rules<'v>(&mut self, sec: &Sec<'a>, rules: impl IntoIterator<Item = Rule<'v>>) {
        for (key, value, default, range, unit) in rules {
            self.number(sec, key, value, default, range, unit);
        }
    }

    /// An optional number in `[lo, hi]`; `None` when wrong.
    pub fn number_opt(
        &mut self,
        sec: &Sec<'a>,
        key: &str,
        value: &mut Option<f64>,
        (lo, hi): (f64, f64),
        unit: &str,
    ) {
        if let Some(v) = self.refused(sec, key) {
            self.error(sec, key, describe(v), format!("must be a number ({unit})"));
            *value = Some(lo);
        } else if let Some(x) = value {
            self.number(sec, key, x, lo, (lo, hi), unit);
        }
    }

    /// A number a file must give; in code its default is kept.
    pub fn number_required(
        &mut self,
        sec: &Sec<'a>,
        key: &str,
        value: &mut f64,
        (lo, hi): (f64, f64),
        unit: &str,
    ) {
        if self.reads_file() && self.raw(sec, key).is_none() {
            let message = format!("is missing: a number in [{lo}, {hi}] {unit} is required");
            self.error(sec, key, "", message);
            *value = lo.max(0.0).min(hi);
            return;
        }
        self.number(sec, key, value, lo, (lo, hi), unit);
    }

    /// A whole number in `[lo, hi]`; reset to `default` when not.
    pub fn whole<T>(
        &mut self,
        sec: &Sec<'a>,
        key: &str,
        value: &mut T,
        default: T,
        lo: u64,
        hi: u64,
    ) where
        T: Copy + TryInto<u64> + std::fmt::Display,
    {
        let message = format!("must be a whole number in [{lo}, {hi}]");
        if let Some(v) = self.refused(sec, key) {
            self.error(sec, key, describe(v), message);
        } else {
            let x: u64 = (*value).try_into().unwrap_or(u64::MAX);
            if x >= lo && x <= hi {
                return;
            }
            self.error(sec, key, *value, message);
        }
        *value = default;
    }

    /// A flag (serde refuses anything but a boolean).
    pub fn flag(&mut self, sec: &Sec<'a>, key: &str) {
        if let Some(v) = self.refused(sec, key) {
            self.error(sec, key, describe(v), "must be true or false");
        }
    }

    /// A string (serde refuses anything else).
    pub fn text(&mut self, sec: &Sec<'a>, key: &str) {
        if let Some(v) = self.refused(sec, key) {
            self.error(sec, key, describe(v), "must be a string");
        }
    }

    /// A non-empty string naming `what`; `false` when there is none.
    pub fn text_required(&mut self, sec: &Sec<'a>, key: &str, value: &str, what: &str) -> bool {
        let raw = self.raw(sec, key);
        if raw.is_none() && (self.reads_file() || value.is_empty()) {
            self.error(sec, key, "", format!("is missing: {what} is required"));
            false
        } else if self.refused(sec, key).is_some() || value.trim().is_empty() {
            let shown = raw.map_or(format!("\"{value}\""), describe);
            self.error(
                sec,
                key,
                shown,
                format!("must be a non-empty string: {what}"),
            );
            false
        } else {
            true
        }
    }

    /// One of a fixed set of words (serde refuses the others).
    pub fn choice<T: Choice>(&mut self, sec: &Sec<'a>, key: &str) {
        let Some(v) = self.refused(sec, key) else {
            return;
        };
        let names = T::NAMES.join(", ");
        match v {
            Value::String(s) => {
                let message = format!("must be one of {names}{}", did_you_mean(s, T::NAMES));
                self.error(sec, key, format!("\"{s}\""), message);
            }
            other => self.error(sec, key, describe(other), format!("must be one of {names}")),
        }
    }

    /// An array of numbers in `[lo, hi]` of a length in `len`. Judged on the file's value when
    /// there is one (so messages show it as written), else on `typed`. Returns the numbers, or
    /// `None` when something is wrong (the caller keeps its default).
    pub fn numbers(
        &mut self,
        sec: &Sec<'a>,
        key: &str,
        typed: &[f64],
        (len, (lo, hi)): ((usize, usize), (f64, f64)),
        unit: &str,
    ) -> Option<Vec<f64>> {
        let (items, whole): (Vec<(Option<f64>, String)>, String) = match self.raw(sec, key) {
            Some(Value::Array(items)) => (
                items.iter().map(|v| (as_f64(v), describe(v))).collect(),
                describe(&Value::Array(items.clone())),
            ),
            Some(v) => {
                let message = format!("must be an array of numbers ({unit})");
                self.error(sec, key, describe(v), message);
                return None;
            }
            None => (
                typed.iter().map(|&x| (Some(x), x.to_string())).collect(),
                format!("{typed:?}"),
            ),
        };
        if items.len() < len.0 || items.len() > len.1 {
            let allowed = if len.0 == len.1 {
                format!("exactly {}", len.0)
            } else {
                format!("{} to {}", len.0, len.1)
            };
            self.error(
                sec,
                key,
                whole,
                format!("must hold {allowed} numbers ({unit})"),
            );
            return None;
        }
        let mut out = Vec::with_capacity(items.len());
        for (i, (x, shown)) in items.into_iter().enumerate() {
            match x {
                Some(x) if x.is_finite() && x >= lo && x <= hi => out.push(x),
                _ => {
                    let message = format!("must be a number in [{lo}, {hi}] {unit}");
                    self.error(sec, &format!("{key}[{i}]"), shown, message);
                    return None;
                }
            }
        }
        Some(out)
    }

    /// [`Checker::numbers`] for a pair, reset to `default` when wrong.
    pub fn pair(
        &mut self,
        sec: &Sec<'a>,
        key: &str,
        value: &mut [f64; 2],
        default: [f64; 2],
        range: (f64, f64),
        unit: &str,
    ) {
        if self
            .numbers(sec, key, value, ((2, 2), range), unit)
            .is_none()
        {
            *value = default;
        }
    }
}
