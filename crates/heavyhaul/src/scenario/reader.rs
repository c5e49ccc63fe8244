//! A checked walk over a parsed TOML table: every read names its dotted key, converts and
//! range-checks the value, and records what was read so that unknown keys can be reported (with a
//! "did you mean" when close). All errors of a file are collected in one pass.

use crate::error::InputError;
use crate::text::did_you_mean;
use std::cell::RefCell;
use std::path::Path;
use toml::{Table, Value};

/// Collects errors for one file.
pub struct Reader<'f> {
    pub file: &'f Path,
    pub errors: RefCell<Vec<InputError>>,
}

impl<'f> Reader<'f> {
    pub fn new(file: &'f Path) -> Self {
        Reader {
            file,
            errors: RefCell::new(Vec::new()),
        }
    }

    pub fn error(&self, key: &str, value: impl std::fmt::Display, message: impl Into<String>) {
        self.errors
            .borrow_mut()
            .push(InputError::key(self.file, key, value, message));
    }

    pub fn root<'t>(&'t self, table: &'t Table) -> Section<'t, 'f> {
        Section {
            reader: self,
            table: Some(table),
            path: String::new(),
            known: RefCell::new(Vec::new()),
        }
    }
}

/// One table of the file (possibly absent: then every read gives its default).
pub struct Section<'t, 'f> {
    reader: &'t Reader<'f>,
    table: Option<&'t Table>,
    path: String,
    known: RefCell<Vec<&'static str>>,
}

fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

impl<'t, 'f> Section<'t, 'f> {
    pub fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn get(&self, key: &'static str) -> Option<&'t Value> {
        self.known.borrow_mut().push(key);
        self.table.and_then(|t| t.get(key))
    }

    pub fn error(&self, key: &str, value: impl std::fmt::Display, message: impl Into<String>) {
        self.reader.error(&self.key_path(key), value, message);
    }

    /// Whether the key is present.
    pub fn has(&self, key: &'static str) -> bool {
        self.get(key).is_some()
    }

    /// A sub-table (absent is fine: defaults apply).
    pub fn section(&self, key: &'static str) -> Section<'t, 'f> {
        let table = match self.get(key) {
            None => None,
            Some(Value::Table(t)) => Some(t),
            Some(other) => {
                self.error(key, describe(other), "must be a table ([section])");
                None
            }
        };
        Section {
            reader: self.reader,
            table,
            path: self.key_path(key),
            known: RefCell::new(Vec::new()),
        }
    }

    /// A number in `[lo, hi]` (integers are accepted as numbers).
    pub fn f64_in(&self, key: &'static str, default: f64, lo: f64, hi: f64, unit: &str) -> f64 {
        match self.get(key) {
            None => default,
            Some(v) => match as_f64(v) {
                Some(x) if x.is_finite() && x >= lo && x <= hi => x,
                Some(x) => {
                    self.error(key, x, format!("must lie in [{lo}, {hi}] {unit}"));
                    default
                }
                None => {
                    self.error(key, describe(v), format!("must be a number ({unit})"));
                    default
                }
            },
        }
    }

    /// A required number in `[lo, hi]`.
    pub fn f64_required(&self, key: &'static str, lo: f64, hi: f64, unit: &str) -> f64 {
        if !self.has(key) {
            self.error(
                key,
                "",
                format!("is missing: a number in [{lo}, {hi}] {unit} is required"),
            );
            return lo.max(0.0).min(hi);
        }
        self.f64_in(key, lo, lo, hi, unit)
    }

    /// An optional number in `[lo, hi]`.
    pub fn f64_opt(&self, key: &'static str, lo: f64, hi: f64, unit: &str) -> Option<f64> {
        if !self.has(key) {
            return None;
        }
        Some(self.f64_in(key, lo, lo, hi, unit))
    }

    /// An integer in `[lo, hi]`.
    pub fn u64_in(&self, key: &'static str, default: u64, lo: u64, hi: u64) -> u64 {
        match self.get(key) {
            None => default,
            Some(Value::Integer(i)) if *i >= lo as i64 && (*i as u64) <= hi => *i as u64,
            Some(v) => {
                self.error(
                    key,
                    describe(v),
                    format!("must be a whole number in [{lo}, {hi}]"),
                );
                default
            }
        }
    }

    pub fn bool_or(&self, key: &'static str, default: bool) -> bool {
        match self.get(key) {
            None => default,
            Some(Value::Boolean(b)) => *b,
            Some(v) => {
                self.error(key, describe(v), "must be true or false");
                default
            }
        }
    }

    pub fn string_or(&self, key: &'static str, default: &str) -> String {
        match self.get(key) {
            None => default.to_string(),
            Some(Value::String(s)) => s.clone(),
            Some(v) => {
                self.error(key, describe(v), "must be a string");
                default.to_string()
            }
        }
    }

    pub fn string_required(&self, key: &'static str, what: &str) -> Option<String> {
        match self.get(key) {
            None => {
                self.error(key, "", format!("is missing: {what} is required"));
                None
            }
            Some(Value::String(s)) if !s.trim().is_empty() => Some(s.clone()),
            Some(v) => {
                self.error(
                    key,
                    describe(v),
                    format!("must be a non-empty string: {what}"),
                );
                None
            }
        }
    }

    /// One of a fixed set of words.
    pub fn choice<T: Copy>(&self, key: &'static str, default: T, options: &[(&str, T)]) -> T {
        let names: Vec<&str> = options.iter().map(|o| o.0).collect();
        match self.get(key) {
            None => default,
            Some(Value::String(s)) => match options.iter().find(|o| o.0 == s) {
                Some(o) => o.1,
                None => {
                    self.error(
                        key,
                        format!("\"{s}\""),
                        format!(
                            "must be one of {}{}",
                            names.join(", "),
                            did_you_mean(s, &names)
                        ),
                    );
                    default
                }
            },
            Some(v) => {
                self.error(
                    key,
                    describe(v),
                    format!("must be one of {}", names.join(", ")),
                );
                default
            }
        }
    }

    /// An array of numbers, each in `[lo, hi]`, of length in `[min_len, max_len]`.
    pub fn f64_array(
        &self,
        key: &'static str,
        default: &[f64],
        len: (usize, usize),
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Vec<f64> {
        match self.get(key) {
            None => default.to_vec(),
            Some(Value::Array(items)) => {
                let values: Vec<Option<f64>> = items.iter().map(as_f64).collect();
                if items.len() < len.0 || items.len() > len.1 {
                    let allowed = if len.0 == len.1 {
                        format!("exactly {}", len.0)
                    } else {
                        format!("{} to {}", len.0, len.1)
                    };
                    self.error(
                        key,
                        describe(&Value::Array(items.clone())),
                        format!("must hold {allowed} numbers ({unit})"),
                    );
                    return default.to_vec();
                }
                let mut out = Vec::with_capacity(values.len());
                for (i, v) in values.into_iter().enumerate() {
                    match v {
                        Some(x) if x.is_finite() && x >= lo && x <= hi => out.push(x),
                        _ => {
                            self.error(
                                &format!("{key}[{i}]"),
                                describe(&items[i]),
                                format!("must be a number in [{lo}, {hi}] {unit}"),
                            );
                            return default.to_vec();
                        }
                    }
                }
                out
            }
            Some(v) => {
                self.error(
                    key,
                    describe(v),
                    format!("must be an array of numbers ({unit})"),
                );
                default.to_vec()
            }
        }
    }

    /// Reports every key of this table that no read asked for.
    pub fn finish(&self) {
        let Some(t) = self.table else { return };
        let known = self.known.borrow();
        for (k, v) in t {
            if !known.contains(&k.as_str()) {
                let mut allowed: Vec<&str> = known.clone();
                allowed.sort_unstable();
                allowed.dedup();
                self.error(
                    k,
                    describe(v),
                    format!(
                        "unknown key{}; allowed here: {}",
                        did_you_mean(k, &allowed),
                        allowed.join(", ")
                    ),
                );
            }
        }
    }
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Line (1-based) of a byte offset in a text.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
