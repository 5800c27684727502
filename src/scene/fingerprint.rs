//! The physics fingerprint of a scene: every key of the scene file as written (dotted
//! `table.key` names, values in TOML notation) except those that may change between a
//! checkpoint and `--resume` ([`RESUME_FREE_KEYS`]). A checkpoint stores it; resuming with a
//! scene whose fingerprint differs is refused with the changed keys named.
//!
//! Keys are compared as written: adding a key at its default value counts as a change (the
//! fingerprint does not know the defaults, and a refused resume is cheap while a silently
//! wrong one is not). Layout keys (`scene.output_interval`, `output.bins`, `output.probes`)
//! are part of it: they fix the rows and columns of the files being continued.

use std::collections::BTreeMap;

use super::SceneError;

/// Keys that may change on `--resume`: the end time and the output settings that do not
/// change the layout of the CSV files being continued.
pub const RESUME_FREE_KEYS: &[&str] = &[
    "scene.t_end",
    "output.significant_figures",
    "output.figures",
    "output.vtk",
];

/// Dotted key → value (TOML notation) of every fingerprinted key.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Fingerprint(pub BTreeMap<String, String>);

/// One key whose value differs between two fingerprints (None: absent).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyChange {
    pub key: String,
    pub before: Option<String>,
    pub after: Option<String>,
}

impl std::fmt::Display for KeyChange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let show = |v: &Option<String>| v.clone().unwrap_or_else(|| "(absent)".into());
        write!(
            f,
            "{} ({} → {})",
            self.key,
            show(&self.before),
            show(&self.after)
        )
    }
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => flatten(&key, sub, out),
            v => {
                if !RESUME_FREE_KEYS.contains(&key.as_str()) {
                    out.insert(key, v.to_string());
                }
            }
        }
    }
}

impl Fingerprint {
    /// The fingerprint of scene text.
    pub fn of_text(text: &str) -> Result<Self, SceneError> {
        let t: toml::Table = toml::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))?;
        let mut m = BTreeMap::new();
        flatten("", &t, &mut m);
        Ok(Fingerprint(m))
    }

    /// The keys whose values differ from `self` (the checkpoint's) in `now`, sorted by key.
    pub fn changes(&self, now: &Fingerprint) -> Vec<KeyChange> {
        let mut keys: Vec<&String> = self.0.keys().chain(now.0.keys()).collect();
        keys.sort();
        keys.dedup();
        keys.into_iter()
            .filter_map(|k| {
                let (b, a) = (self.0.get(k), now.0.get(k));
                (b != a).then(|| KeyChange {
                    key: k.clone(),
                    before: b.cloned(),
                    after: a.cloned(),
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: &str = "[scene]\nkind = \"couette\"\nt_end = 1.0\noutput_interval = 0.1\n[flow]\nre = 1.0\nwi = 0.5\nbeta = 0.5\n[output]\nfigures = false\n";

    #[test]
    fn physics_change_is_named_and_t_end_is_free() {
        let a = Fingerprint::of_text(A).unwrap();
        let t = Fingerprint::of_text(&A.replace("t_end = 1.0", "t_end = 3.0")).unwrap();
        assert!(a.changes(&t).is_empty());
        let f = Fingerprint::of_text(&A.replace("figures = false", "figures = true")).unwrap();
        assert!(a.changes(&f).is_empty());
        let w = Fingerprint::of_text(&A.replace("wi = 0.5", "wi = 0.7")).unwrap();
        let c = a.changes(&w);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].key, "flow.wi");
        assert_eq!(c[0].to_string(), "flow.wi (0.5 → 0.7)");
        let added = Fingerprint::of_text(&format!("{A}[polymer]\nseed = 3\n")).unwrap();
        assert_eq!(a.changes(&added)[0].key, "polymer.seed");
        assert_eq!(a.changes(&added)[0].before, None);
    }
}
