//! The settings as a TOML tree: paths, overlays with their checks, and the
//! way back to [`Settings`].

use toml::{Table, Value};

use super::{reference, Settings, SettingsError};

/// The settings as a TOML table, every setting present.
pub(super) fn to_table(s: &Settings) -> Table {
    // Plain numbers, switches, names and tables of them: always a table.
    Table::try_from(s).unwrap_or_default()
}

/// Back from a tree that [`overlay`] checked.
pub(super) fn from_table(t: Table) -> Result<Settings, SettingsError> {
    Settings::deserialize_table(t)
}

impl Settings {
    fn deserialize_table(t: Table) -> Result<Self, SettingsError> {
        Value::Table(t)
            .try_into()
            .map_err(|e: toml::de::Error| SettingsError::WrongType {
                path: "the settings".to_string(),
                expected: e.to_string().trim_end().to_string(),
            })
    }
}

/// What a value of the kind of `current` may be, in words.
fn kind_of(current: &Value, path: &str) -> String {
    match current {
        Value::Float(_) => "a number".to_string(),
        Value::Integer(_) => "an integer".to_string(),
        Value::Boolean(_) => "true or false".to_string(),
        Value::String(_) => match reference::choices(path) {
            Some(names) => format!("one of: {}", names.join(", ")),
            None => "a name".to_string(),
        },
        _ => "a value".to_string(),
    }
}

/// `value` as a value of the setting that holds `current` now at `path`,
/// or why not.
fn checked(current: &Value, value: Value, path: &str) -> Result<Value, SettingsError> {
    let wrong = || SettingsError::WrongType {
        path: path.to_string(),
        expected: kind_of(current, path),
    };
    match (current, value) {
        (Value::Table(_), _) | (_, Value::Table(_)) => Err(SettingsError::NotAGroup {
            path: path.to_string(),
        }),
        (Value::Float(_), Value::Float(x)) => Ok(Value::Float(x)),
        // A whole number where a number is due: `toe_off_s = 1`.
        #[allow(clippy::cast_precision_loss)]
        (Value::Float(_), Value::Integer(i)) => Ok(Value::Float(i as f64)),
        (Value::Integer(_), Value::Integer(i)) => Ok(Value::Integer(i)),
        (Value::Boolean(_), Value::Boolean(b)) => Ok(Value::Boolean(b)),
        (Value::String(_), Value::String(name)) => match reference::choices(path) {
            Some(names) if !names.iter().any(|n| *n == name) => Err(wrong()),
            _ => Ok(Value::String(name)),
        },
        _ => Err(wrong()),
    }
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn unknown(path: String, level: &Table, prefix: &str) -> SettingsError {
    SettingsError::UnknownSetting {
        path,
        known: level.keys().map(|k| join(prefix, k)).collect(),
    }
}

/// Puts every value of `over` into `base` at the same path, checking each.
pub(super) fn overlay(base: &mut Table, over: Table, prefix: &str) -> Result<(), SettingsError> {
    for (key, value) in over {
        let path = join(prefix, &key);
        // The error lists this level's keys: build it before the borrow.
        if !base.contains_key(&key) {
            return Err(unknown(path, base, prefix));
        }
        let Some(current) = base.get_mut(&key) else {
            continue;
        };
        match (current, value) {
            (Value::Table(inner), Value::Table(more)) => overlay(inner, more, &path)?,
            (current, value) => *current = checked(current, value, &path)?,
        }
    }
    Ok(())
}

/// Sets the value at the dotted `path`.
pub(super) fn set_path(base: &mut Table, path: &str, value: Value) -> Result<(), SettingsError> {
    let mut level = base;
    let mut prefix = String::new();
    let mut keys = path.split('.').peekable();
    while let Some(key) = keys.next() {
        let here = join(&prefix, key);
        if !level.contains_key(key) {
            return Err(unknown(here, level, &prefix));
        }
        let Some(slot) = level.get_mut(key) else {
            break;
        };
        if keys.peek().is_none() {
            *slot = checked(slot, value, &here)?;
            return Ok(());
        }
        match slot {
            Value::Table(inner) => level = inner,
            _ => {
                return Err(SettingsError::UnknownSetting {
                    path: path.to_string(),
                    known: vec![here],
                })
            }
        }
        prefix = here;
    }
    Err(SettingsError::NotAGroup {
        path: path.to_string(),
    })
}

/// Every setting as `(path, value)`, in the tree's order.
pub(super) fn flatten(s: &Settings) -> Vec<(String, Value)> {
    fn walk(t: &Table, prefix: &str, out: &mut Vec<(String, Value)>) {
        for (k, v) in t {
            let path = join(prefix, k);
            match v {
                Value::Table(inner) => walk(inner, &path, out),
                v => out.push((path, v.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk(&to_table(s), "", &mut out);
    out
}
