//! Resolving object and region names. Patterns refer to objects by name or id and to regions by
//! name; the caller supplies the tables (a scene's objects, an edit document's regions).

use crate::ast::ObjectSet;
use crate::error::PatternError;
use std::cell::RefCell;
use std::collections::HashMap;

/// Object and region names known to the caller.
#[derive(Clone, Debug, Default)]
pub struct Names {
    objects: RefCell<Vec<String>>,
    by_name: RefCell<HashMap<String, u32>>,
    regions: RefCell<Vec<String>>,
    emissive: Vec<u32>,
    background: Vec<u32>,
    /// Unknown object names get new ids instead of being errors (syntax checks without a scene).
    permissive: bool,
    /// Unknown region names get ids (regions are defined later, by an edit document).
    any_region: bool,
}

impl Names {
    /// Tables of object names (index = id) and region names (index = region id).
    pub fn new(objects: Vec<String>, regions: Vec<String>) -> Self {
        let by_name = objects
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i as u32))
            .collect();
        Self {
            objects: RefCell::new(objects),
            by_name: RefCell::new(by_name),
            regions: RefCell::new(regions),
            ..Default::default()
        }
    }

    /// A table that invents an id for every unknown object or region name.
    pub fn permissive() -> Self {
        Self {
            permissive: true,
            ..Default::default()
        }
    }

    /// Accept any region name, numbering new ones as they appear.
    pub fn with_any_regions(mut self) -> Self {
        self.any_region = true;
        self
    }

    /// The same table with exactly these regions (index = region id): unknown region names are
    /// errors again (unless the table is permissive), as in an edit document that defines its
    /// regions.
    pub fn with_regions(mut self, regions: Vec<String>) -> Self {
        self.regions = RefCell::new(regions);
        self.any_region = false;
        self
    }

    /// Declare which objects are emissive surfaces (OSL `O`) and environment lights (OSL `B`).
    pub fn with_light_classes(mut self, emissive: Vec<u32>, background: Vec<u32>) -> Self {
        self.emissive = emissive;
        self.background = background;
        self
    }

    /// Emissive surface objects.
    pub fn emissive(&self) -> &[u32] {
        &self.emissive
    }

    /// Environment light objects.
    pub fn background(&self) -> &[u32] {
        &self.background
    }

    /// Id of an object name, or of a decimal id below the number of objects (any decimal id
    /// in a permissive table).
    pub fn object(&self, name: &str) -> Option<u32> {
        if let Some(&id) = self.by_name.borrow().get(name) {
            return Some(id);
        }
        if let Ok(id) = name.parse::<u32>() {
            return (self.permissive || (id as usize) < self.objects.borrow().len()).then_some(id);
        }
        if self.permissive {
            let mut objects = self.objects.borrow_mut();
            let id = objects.len() as u32;
            objects.push(name.to_string());
            self.by_name.borrow_mut().insert(name.to_string(), id);
            return Some(id);
        }
        None
    }

    /// The one-object set named `name` (found at 1-based `column`), or an error suggesting
    /// the nearest known names.
    pub fn object_set(&self, name: &str, column: usize) -> Result<ObjectSet, PatternError> {
        let id = self.object(name).ok_or_else(|| PatternError::UnknownName {
            column,
            what: "object",
            name: name.to_string(),
            suggestions: self.suggest(name),
        })?;
        Ok(ObjectSet {
            ids: vec![id],
            negated: false,
        })
    }

    /// Name of an object id, if it has one.
    pub fn object_name(&self, id: u32) -> Option<String> {
        self.objects.borrow().get(id as usize).cloned()
    }

    /// Id of a region name (or of a decimal region id: below the number of regions unless the
    /// table accepts any region).
    pub fn region(&self, name: &str) -> Option<u32> {
        if let Some(i) = self.regions.borrow().iter().position(|r| r == name) {
            return Some(i as u32);
        }
        if let Ok(id) = name.parse::<u32>() {
            let known = (id as usize) < self.regions.borrow().len();
            return (self.permissive || self.any_region || known).then_some(id);
        }
        if self.permissive || self.any_region {
            let mut regions = self.regions.borrow_mut();
            regions.push(name.to_string());
            return Some((regions.len() - 1) as u32);
        }
        None
    }

    /// Name of a region id.
    pub fn region_name(&self, id: u32) -> Option<String> {
        self.regions.borrow().get(id as usize).cloned()
    }

    /// Up to three known object names closest to `name` (Levenshtein distance).
    pub fn suggest(&self, name: &str) -> Vec<String> {
        let objects = self.objects.borrow();
        let mut scored: Vec<(usize, &String)> = objects
            .iter()
            .map(|n| (edit_distance(name, n), n))
            .collect();
        scored.sort();
        scored
            .into_iter()
            .filter(|(d, n)| *d <= (n.len().max(name.len()) / 2).max(2))
            .take(3)
            .map(|(_, n)| n.clone())
            .collect()
    }
}

/// Levenshtein distance over chars.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + (ca != *cb) as usize)
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_ids_beyond_the_tables_are_unknown() {
        let names = Names::new(vec!["key".into(), "floor".into()], vec!["P".into()]);
        assert_eq!(names.object("1"), Some(1));
        assert_eq!(names.object("2"), None);
        assert_eq!(names.object("4294967295"), None);
        assert_eq!(names.region("0"), Some(0));
        assert_eq!(names.region("1"), None);
        assert_eq!(Names::permissive().object("99"), Some(99));
        let any = Names::new(vec![], vec![]).with_any_regions();
        assert_eq!(any.region("3"), Some(3));
    }
}
