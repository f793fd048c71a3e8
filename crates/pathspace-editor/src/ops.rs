//! Document operations, the editor's unit of change and of undo (DESIGN.md "The editor"): each
//! rewrites the document's JSON form and is accepted only if the result passes the same loader
//! checks as a file, so what the editor holds is always a document `pathspace render --edits`
//! accepts.

use pathspace_edit::EditDocument;
use pathspace_paths::Names;
use serde_json::{Value, json};

/// The document, its undo and redo stacks, and the file it belongs to.
pub struct DocState {
    /// The document as JSON (what operations rewrite).
    pub json: Value,
    /// The parsed document.
    pub doc: EditDocument,
    undo: Vec<Value>,
    redo: Vec<Value>,
    /// The JSON last saved or loaded.
    saved: Value,
    names: Names,
    lights: Vec<u32>,
    /// The merge key of the last operation: a following one with the same key (the rest of
    /// a drag) changes that undo step instead of adding one.
    merging: Option<String>,
}

/// Most undo steps kept.
const UNDO_DEPTH: usize = 512;

impl DocState {
    /// A state holding `doc`, checked against the scene's `names` and `lights`.
    pub fn new(doc: EditDocument, names: Names, lights: Vec<u32>) -> Self {
        let json = doc.to_json();
        Self {
            saved: json.clone(),
            json,
            doc,
            undo: vec![],
            redo: vec![],
            names,
            lights,
            merging: None,
        }
    }

    /// Whether there are changes since the last save or load.
    pub fn dirty(&self) -> bool {
        self.json != self.saved
    }

    /// Whether an undo (redo) step exists.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether a redo step exists.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Check `json` with the loader; the parsed document or the loader's message.
    fn check(&self, json: &Value) -> Result<EditDocument, String> {
        EditDocument::parse(&json.to_string(), &self.names, &self.lights).map_err(|e| e.to_string())
    }

    /// Replace the document by `json` if it is valid, recording the old one for undo unless
    /// the operation continues the last one (same `merge` key).
    fn commit(&mut self, json: Value, merge: Option<&str>) -> Result<(), String> {
        let doc = self.check(&json)?;
        // Held in the document's own written form, so that what is saved is what is held.
        let json = doc.to_json();
        let continues = merge.is_some() && self.merging.as_deref() == merge;
        self.merging = merge.map(str::to_string);
        // A change to what is already there (a slider's repeated value) is no undo step.
        if json == self.json {
            return Ok(());
        }
        let old = std::mem::replace(&mut self.json, json);
        self.doc = doc;
        self.redo.clear();
        if continues && !self.undo.is_empty() {
            return Ok(());
        }
        self.undo.push(old);
        if self.undo.len() > UNDO_DEPTH {
            self.undo.remove(0);
        }
        self.redo.clear();
        Ok(())
    }

    /// Apply operation `op` (see docs/editor-protocol.md); operations with the same `merge`
    /// key in a row make one undo step.
    pub fn apply(&mut self, op: &Value, merge: Option<&str>) -> Result<(), String> {
        let kind = op
            .get("kind")
            .and_then(Value::as_str)
            .ok_or("op: missing 'kind'")?;
        let mut json = self.json.clone();
        let index = |key: &str| -> Result<usize, String> {
            op.get(key)
                .and_then(Value::as_u64)
                .map(|i| i as usize)
                .ok_or(format!("{kind}: '{key}' must be an index"))
        };
        match kind {
            "insert_edit" => {
                let edit = op.get("edit").ok_or("insert_edit: missing 'edit'")?.clone();
                let list = edits(&mut json)?;
                let i = index("index").unwrap_or(list.len()).min(list.len());
                list.insert(i, edit);
            }
            "remove_edit" => {
                let i = index("index")?;
                let list = edits(&mut json)?;
                if i >= list.len() {
                    return Err(format!("remove_edit: no edit {i}"));
                }
                list.remove(i);
            }
            "move_edit" => {
                let (from, to) = (index("from")?, index("to")?);
                let list = edits(&mut json)?;
                if from >= list.len() || to >= list.len() {
                    return Err(format!("move_edit: {from} → {to} out of range"));
                }
                let e = list.remove(from);
                list.insert(to, e);
            }
            "set" => {
                let path = op
                    .get("path")
                    .and_then(Value::as_str)
                    .ok_or("set: missing 'path'")?;
                let value = op.get("value").ok_or("set: missing 'value'")?.clone();
                *slot(&mut json, path)? = value;
            }
            "set_region" => {
                let name = op
                    .get("name")
                    .and_then(Value::as_str)
                    .ok_or("set_region: missing 'name'")?;
                let root = json
                    .as_object_mut()
                    .ok_or("the document is not an object")?;
                let regions = root
                    .entry("regions")
                    .or_insert_with(|| json!({}))
                    .as_object_mut()
                    .ok_or("'regions' is not an object")?;
                match op.get("region") {
                    Some(Value::Null) | None => {
                        regions.remove(name);
                    }
                    Some(r) => {
                        regions.insert(name.to_string(), r.clone());
                    }
                }
            }
            "set_key" => {
                let path = op
                    .get("path")
                    .and_then(Value::as_str)
                    .ok_or("set_key: missing 'path'")?;
                let t = op
                    .get("t")
                    .and_then(Value::as_f64)
                    .ok_or("set_key: 't' must be a number")?;
                let value = op.get("value").ok_or("set_key: missing 'value'")?.clone();
                set_key(slot(&mut json, path)?, t, value);
            }
            "replace" => {
                json = op
                    .get("document")
                    .ok_or("replace: missing 'document'")?
                    .clone();
            }
            other => return Err(format!("unknown operation '{other}'")),
        }
        self.commit(json, merge)
    }

    /// Undo the last operation; false when there is none.
    pub fn undo(&mut self) -> bool {
        let Some(prev) = self.undo.pop() else {
            return false;
        };
        self.merging = None;
        let cur = std::mem::replace(&mut self.json, prev);
        self.redo.push(cur);
        self.doc = self
            .check(&self.json)
            .expect("an undo step was a valid document");
        true
    }

    /// Redo the last undone operation; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some(next) = self.redo.pop() else {
            return false;
        };
        self.merging = None;
        let cur = std::mem::replace(&mut self.json, next);
        self.undo.push(cur);
        self.doc = self
            .check(&self.json)
            .expect("a redo step was a valid document");
        true
    }

    /// Mark the current document as saved.
    pub fn mark_saved(&mut self) {
        self.saved = self.json.clone();
    }

    /// Replace the document by one loaded from disk (an undoable change).
    pub fn revert_to(&mut self, doc: EditDocument) {
        self.merging = None;
        let json = doc.to_json();
        let old = std::mem::replace(&mut self.json, json);
        self.doc = doc;
        self.undo.push(old);
        self.redo.clear();
        self.saved = self.json.clone();
    }
}

/// The document's edit list (created when missing).
fn edits(json: &mut Value) -> Result<&mut Vec<Value>, String> {
    let root = json
        .as_object_mut()
        .ok_or("the document is not an object")?;
    root.entry("edits")
        .or_insert_with(|| json!([]))
        .as_array_mut()
        .ok_or_else(|| "'edits' is not an array".into())
}

/// The value at JSON path `path` (`edits[0].transform.translate`), created as an object member
/// when its parent exists and the last step is a key.
fn slot<'a>(json: &'a mut Value, path: &str) -> Result<&'a mut Value, String> {
    let mut cur = json;
    let steps = steps(path)?;
    let last = steps.len().saturating_sub(1);
    for (k, step) in steps.into_iter().enumerate() {
        cur = match step {
            Step::Key(key) => {
                let obj = cur
                    .as_object_mut()
                    .ok_or(format!("{path}: '{key}' is not inside an object"))?;
                if k == last {
                    obj.entry(key).or_insert(Value::Null)
                } else {
                    obj.get_mut(&key).ok_or(format!("{path}: no '{key}'"))?
                }
            }
            Step::Index(i) => cur
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .ok_or(format!("{path}: no element {i}"))?,
        };
    }
    Ok(cur)
}

enum Step {
    Key(String),
    Index(usize),
}

/// Parse a JSON path of keys and `[index]` steps.
fn steps(path: &str) -> Result<Vec<Step>, String> {
    let mut out = vec![];
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            out.push(Step::Key(key.to_string()));
        }
        while let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']').ok_or(format!("{path}: unclosed '['"))?;
            let i = r[..end]
                .parse()
                .map_err(|_| format!("{path}: bad index '{}'", &r[..end]))?;
            out.push(Step::Index(i));
            rest = &r[end + 1..];
        }
        if !rest.is_empty() {
            return Err(format!("{path}: unexpected '{rest}'"));
        }
    }
    if out.is_empty() {
        return Err("an empty path".into());
    }
    Ok(out)
}

/// Set a keyframe at time `t` in the track at `slot` (a plain value becomes a track holding it
/// at t = 0 unless the key replaces it).
fn set_key(slot: &mut Value, t: f64, value: Value) {
    let mut keys: Vec<(f64, Value)> = match slot.get("keys").and_then(Value::as_array) {
        Some(k) => k
            .iter()
            .filter_map(|k| Some((k.get("t")?.as_f64()?, k.get("v")?.clone())))
            .collect(),
        None if slot.is_null() => vec![],
        None => vec![(0.0, slot.clone())],
    };
    keys.retain(|(kt, _)| (kt - t).abs() > 1e-9);
    keys.push((t, value));
    keys.sort_by(|a, b| a.0.total_cmp(&b.0));
    let interp = slot.get("interp").cloned();
    let mut track = json!({ "keys": keys.into_iter().map(|(t, v)| json!({"t": t, "v": v})).collect::<Vec<_>>() });
    if let Some(i) = interp {
        track["interp"] = i;
    }
    *slot = track;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_keys_and_indices() {
        let mut v = json!({"edits": [{"transform": {"translate": [0, 0, 0]}}]});
        *slot(&mut v, "edits[0].transform.translate").unwrap() = json!([1, 2, 3]);
        assert_eq!(v["edits"][0]["transform"]["translate"], json!([1, 2, 3]));
        assert!(slot(&mut v, "edits[3].x").is_err());
        assert!(slot(&mut v, "edits[x]").is_err());
    }

    fn state() -> DocState {
        let names = Names::default();
        DocState::new(EditDocument::new(), names, vec![])
    }

    #[test]
    fn a_drag_is_one_undo_step() {
        let mut s = state();
        let color = |v: f64| json!({"kind": "insert_edit", "index": 0, "edit": {"type": "color", "filter": "L D E", "scale": [v, 1, 1]}});
        s.apply(&color(2.0), None).unwrap();
        let set = |v: f64| json!({"kind": "set", "path": "edits[0].scale", "value": [v, 1, 1]});
        for v in [3.0, 4.0, 5.0] {
            s.apply(&set(v), Some("drag 1")).unwrap();
        }
        assert_eq!(s.json["edits"][0]["scale"], json!([5, 1, 1]));
        assert!(s.undo());
        assert_eq!(s.json["edits"][0]["scale"], json!([2, 1, 1]));
        assert!(s.redo());
        assert_eq!(s.json["edits"][0]["scale"], json!([5, 1, 1]));
        // A new drag (another key), or the same key after an undo, is a step of its own.
        s.apply(&set(6.0), Some("drag 2")).unwrap();
        s.apply(&set(7.0), Some("drag 2")).unwrap();
        assert!(s.undo());
        assert_eq!(s.json["edits"][0]["scale"], json!([5, 1, 1]));
        s.apply(&set(8.0), Some("drag 2")).unwrap();
        assert!(s.undo());
        assert_eq!(s.json["edits"][0]["scale"], json!([5, 1, 1]));
        assert!(s.undo());
        assert!(s.undo());
        assert!(!s.can_undo());
    }

    #[test]
    fn keys_turn_values_into_sorted_tracks() {
        let mut v = json!([0, 0, 0]);
        set_key(&mut v, 2.0, json!([1, 0, 0]));
        assert_eq!(
            v,
            json!({"keys": [{"t": 0.0, "v": [0, 0, 0]}, {"t": 2.0, "v": [1, 0, 0]}]})
        );
        set_key(&mut v, 1.0, json!([5, 0, 0]));
        set_key(&mut v, 2.0, json!([2, 0, 0]));
        let ts: Vec<f64> = v["keys"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k["t"].as_f64().unwrap())
            .collect();
        assert_eq!(ts, [0.0, 1.0, 2.0]);
        assert_eq!(v["keys"][2]["v"], json!([2, 0, 0]));
    }
}
