//! Layered configuration: the embedded default at the bottom, then each
//! file in turn, each setting any subset of keys over what lies beneath.
//! Tables merge key by key; an array of tables (`[[cameras]]`) replaces the
//! one beneath, each entry filling its missing keys from the entry at the
//! same index below; any other value replaces. The merged table is then
//! read with unknown keys refused and validated as a whole, and an error
//! names the layer (and line) that set the bad key.

use std::path::{Path, PathBuf};

use super::{Config, ConfigError, ConfigSource, DEFAULT_TOML, locate};

/// The system configuration the installed service reads.
pub const SYSTEM_CONFIG: &str = "/etc/visroad/visroad.toml";
/// Names another system file than [`SYSTEM_CONFIG`] (empty: none), for
/// packages installed under another prefix and for tests.
pub const SYSTEM_CONFIG_ENV: &str = "VISROAD_SYSTEM_CONFIG";

/// One file's text and where it came from.
#[derive(Debug, Clone)]
pub struct Layer {
    pub source: ConfigSource,
    pub text: String,
}

impl Layer {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = crate::input_file::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self {
            source: ConfigSource::File(path.to_path_buf()),
            text,
        })
    }
}

/// The effective configuration, with what it was built from.
#[derive(Debug, Clone)]
pub struct Layered {
    pub config: Config,
    /// The whole effective configuration as TOML (the embedded default's
    /// text, comments and all, when no file was read).
    pub text: String,
    /// The files applied over the embedded default, in order.
    pub files: Vec<PathBuf>,
}

/// The files read when no `--config` is given, lowest first: the system
/// file, then `$XDG_CONFIG_HOME/visroad/visroad.toml` (`~/.config` when
/// unset); those that do not exist are skipped.
pub fn search_path() -> Vec<PathBuf> {
    let system = match std::env::var_os(SYSTEM_CONFIG_ENV) {
        Some(v) if v.is_empty() => None,
        Some(v) => Some(PathBuf::from(v)),
        None => Some(PathBuf::from(SYSTEM_CONFIG)),
    };
    let user = std::env::var_os("XDG_CONFIG_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .map(|dir| dir.join("visroad").join("visroad.toml"));
    [system, user]
        .into_iter()
        .flatten()
        .filter(|p| p.exists())
        .collect()
}

/// Reads `files` in order over the embedded default.
pub fn load_files(files: &[PathBuf]) -> Result<Layered, ConfigError> {
    let layers = files
        .iter()
        .map(|p| Layer::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    merge(&layers)
}

/// `layers` in order over the embedded default.
pub fn merge(layers: &[Layer]) -> Result<Layered, ConfigError> {
    let files = layers
        .iter()
        .filter_map(|l| match &l.source {
            ConfigSource::File(p) => Some(p.clone()),
            ConfigSource::Embedded => None,
        })
        .collect();
    if layers.is_empty() {
        return Ok(Layered {
            config: Config::embedded()?,
            text: DEFAULT_TOML.to_string(),
            files,
        });
    }
    let tables = layers
        .iter()
        .map(|l| parse(&l.text, &l.source))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = stack(&tables);
    let text = to_text(&merged, &layers[layers.len() - 1].source)?;
    let config = match toml::from_str::<Config>(&text) {
        Ok(c) => c,
        Err(e) => return Err(read_error(layers, &tables, &e)),
    };
    if let Err(v) = config.validate() {
        // The top layer that sets the key is the one to fix.
        let (source, line) = layers
            .iter()
            .rev()
            .find_map(|l| locate::line_of(&l.text, &v.key).map(|n| (l.source.clone(), Some(n))))
            .unwrap_or((
                ConfigSource::Embedded,
                locate::line_of(DEFAULT_TOML, &v.key),
            ));
        return Err(ConfigError::Invalid {
            source_name: source,
            key: v.key,
            line,
            message: v.message,
        });
    }
    Ok(Layered {
        config,
        text,
        files,
    })
}

/// The embedded default's table, or a table parsed from another layer.
fn parse(text: &str, source: &ConfigSource) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>().map_err(|e| ConfigError::Parse {
        source_name: source.clone(),
        message: e.to_string().trim_end().to_string(),
    })
}

fn to_text(table: &toml::Table, source: &ConfigSource) -> Result<String, ConfigError> {
    toml::to_string(table).map_err(|e| ConfigError::Parse {
        source_name: source.clone(),
        message: e.to_string(),
    })
}

/// The embedded default with `tables` laid over it in order.
fn stack(tables: &[toml::Table]) -> toml::Table {
    let mut merged = DEFAULT_TOML
        .parse::<toml::Table>()
        .expect("the embedded default is valid TOML (a unit test reads it)");
    for t in tables {
        overlay(&mut merged, t);
    }
    merged
}

fn overlay(into: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (into.get_mut(k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => overlay(a, b),
            (Some(toml::Value::Array(below)), toml::Value::Array(above))
                if above.iter().all(toml::Value::is_table) =>
            {
                let entries = above
                    .iter()
                    .enumerate()
                    .map(|(i, entry)| match (below.get(i), entry) {
                        (Some(toml::Value::Table(b)), toml::Value::Table(a)) => {
                            let mut filled = b.clone();
                            overlay(&mut filled, a);
                            toml::Value::Table(filled)
                        }
                        _ => entry.clone(),
                    })
                    .collect();
                *below = entries;
            }
            _ => {
                into.insert(k.clone(), v.clone());
            }
        }
    }
}

/// A merged table that could not be read as a [`Config`] (an unknown key,
/// a value of the wrong type): blamed on the first layer whose addition
/// makes it unreadable, at the key the reader stopped on.
fn read_error(
    layers: &[Layer],
    tables: &[toml::Table],
    merged_err: &toml::de::Error,
) -> ConfigError {
    let culprit = (1..=tables.len()).find_map(|n| {
        let text = toml::to_string(&stack(&tables[..n])).ok()?;
        let err = toml::from_str::<Config>(&text).err()?;
        Some((n - 1, text, err))
    });
    let Some((i, text, err)) = culprit else {
        return ConfigError::Parse {
            source_name: layers[layers.len() - 1].source.clone(),
            message: merged_err.message().to_string(),
        };
    };
    let source_name = layers[i].source.clone();
    let message = err.message().trim_end().to_string();
    match err.span().and_then(|s| key_at(&text, s.start)) {
        Some(key) => ConfigError::Invalid {
            line: locate::line_of(&layers[i].text, &key),
            source_name,
            key,
            message,
        },
        None => ConfigError::Parse {
            source_name,
            message,
        },
    }
}

/// The dotted key (`vision.vibe.radius`, `cameras[1].device`) written at
/// byte `at` of `text`, TOML in the layout `toml::to_string` writes:
/// `[table]` and `[[array]]` headers, then `key = value` lines.
fn key_at(text: &str, at: usize) -> Option<String> {
    let upto = text.get(..at)?;
    let line_start = upto.rfind('\n').map_or(0, |n| n + 1);
    let line = text[line_start..].lines().next().unwrap_or("").trim();
    let mut table = String::new();
    let mut index = None;
    for l in upto[..line_start].lines().rev().map(str::trim) {
        if let Some(h) = l.strip_prefix("[[").and_then(|h| h.strip_suffix("]]")) {
            table = h.trim().to_string();
            let header = format!("[[{table}]]");
            let before = upto[..line_start]
                .lines()
                .filter(|x| x.trim() == header)
                .count();
            index = Some(before - 1);
            break;
        }
        if let Some(h) = l.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            table = h.trim().to_string();
            break;
        }
    }
    let key = line.split('=').next()?.trim().trim_matches('"');
    if key.is_empty() || key.starts_with('[') {
        return None;
    }
    let prefix = match index {
        Some(i) => format!("{table}[{i}]."),
        None if table.is_empty() => String::new(),
        None => format!("{table}."),
    };
    Some(format!("{prefix}{key}"))
}

#[cfg(test)]
mod tests;
