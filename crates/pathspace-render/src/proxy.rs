//! Path-proxy linking (paper §5.2 and appendix A; DESIGN.md "Proxy link"): a proxy is an
//! affine copy of an object, sharing its geometry, that takes part only in the light
//! transport its filter selects.
//!
//! Every proxied object is a group of N + 1 representations (the original first) under one
//! joint box in the top-level BVH. A path picks one representation per group, uniformly, the
//! first time one of its rays reaches the group's box, and keeps it; its contribution is
//! weighted by N + 1 per group so picked. The path is *valid* when, for every group it picked
//! in, it used the proxy that owns it — the first proxy in stack order whose filter the full
//! path matches — or the original when no proxy's filter matches. Invalid paths contribute
//! nothing. Averaged over the choices this is exactly the edited world: each path class sees
//! its own representation (an identity proxy changes nothing in expectation). Primary rays
//! and camera connections see originals only, so proxies are never directly visible.

use crate::link::LinkTable;
use crate::scene::RenderScene;
use pathspace_accel::{GroupId, Representation};
use pathspace_edit::{FrameEdit, FrameEdits};
use pathspace_math::{Pcg32, Transform};

/// Most groups one path can pick in (beyond, further groups see their original only).
pub const MAX_CHOICES: usize = 8;

/// Which edit owns each proxy representation of each group.
#[derive(Clone, Debug, Default)]
pub struct ProxyTable {
    /// Per group: the edit index of its representations 1, 2, … (empty: no proxies).
    owners: Vec<Vec<u8>>,
    /// Per group and representation: what picking it needs of a full path's filter matches,
    /// (forbid, require) as in [`Needs`].
    needs: Vec<Vec<(u64, u64)>>,
    /// Bit i: edit i is a proxy edit.
    mask: u64,
}

impl ProxyTable {
    /// The table of `owners` (per group, the edit owning each proxy), proxy edits `mask`.
    fn new(owners: Vec<Vec<u8>>, mask: u64) -> Self {
        let needs = (owners.iter())
            .map(|owners| {
                // Proxy r: its owner matched and none before it. The original: no proxy's
                // owner matched.
                let mut before = 0u64;
                let mut needs: Vec<(u64, u64)> = (owners.iter())
                    .map(|&e| {
                        let n = (before, 1u64 << e);
                        before |= 1 << e;
                        n
                    })
                    .collect();
                needs.insert(0, (before, 0));
                needs
            })
            .collect();
        Self {
            owners,
            needs,
            mask,
        }
    }

    /// True when the scene has no proxies.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.mask == 0
    }

    /// Bit i set: edit i is a proxy edit.
    pub fn mask(&self) -> u64 {
        self.mask
    }

    /// The representation a path whose edit filters matched `matched` must use in `group`.
    #[inline]
    pub(crate) fn owner(&self, group: u32, matched: u64) -> u16 {
        let owners = &self.owners[group as usize];
        owners
            .iter()
            .position(|&e| matched >> e & 1 == 1)
            .map_or(0, |k| k as u16 + 1)
    }
}

/// One path's representation choices (inline, `Copy`) and its weight.
#[derive(Clone, Copy, Debug)]
pub struct Choices {
    groups: [u32; MAX_CHOICES],
    reps: [u16; MAX_CHOICES],
    len: u8,
    /// Product of N + 1 over the groups picked in.
    pub weight: f32,
}

impl Default for Choices {
    fn default() -> Self {
        Self::new()
    }
}

impl Choices {
    /// No choices yet.
    pub const fn new() -> Self {
        Self {
            groups: [0; MAX_CHOICES],
            reps: [0; MAX_CHOICES],
            len: 0,
            weight: 1.0,
        }
    }

    /// The picks so far: (group, representation).
    pub fn iter(&self) -> impl Iterator<Item = (u32, u16)> + '_ {
        self.groups[..self.len as usize]
            .iter()
            .copied()
            .zip(self.reps[..self.len as usize].iter().copied())
    }

    /// The representation to test in group `g` with `reps` representations: the earlier pick,
    /// or a new uniform one among those the path can still be valid with — the original, and
    /// each proxy whose filter is still alive (`alive`, bit per edit) — weighted by their
    /// number (appendix A: a representation known not to match is not selected).
    #[inline(always)]
    pub fn choose(
        &mut self,
        g: GroupId,
        reps: &[Representation],
        rng: &mut Pcg32,
        table: &ProxyTable,
        alive: u64,
    ) -> u16 {
        if reps.len() == 1 {
            return 0;
        }
        if let Some(i) = self.groups[..self.len as usize]
            .iter()
            .position(|&x| x == g.0)
        {
            return self.reps[i];
        }
        if self.len as usize == MAX_CHOICES {
            return 0;
        }
        let owners = &table.owners[g.0 as usize];
        let live = |k: usize| k == 0 || alive >> owners[k - 1] & 1 == 1;
        let n = (0..reps.len()).filter(|&k| live(k)).count();
        // The original alone: it owns every full path through this one (none of the group's
        // proxies can match any more), so the path is valid there whatever comes next, and
        // nothing needs recording, drawing or weighting. (Not so in `choose_among`, where a
        // proxy still alive but away from the vertex is left out of the candidates: the pick
        // of the original recorded there makes the paths that proxy owns invalid.)
        if n == 1 {
            return 0;
        }
        let pick = ((rng.next_f32() * n as f32) as usize).min(n - 1);
        let r = (0..reps.len()).filter(|&k| live(k)).nth(pick).unwrap_or(0) as u16;
        self.groups[self.len as usize] = g.0;
        self.reps[self.len as usize] = r;
        self.len += 1;
        self.weight *= n as f32;
        r
    }

    /// Pick uniformly among `candidates` (representations of group `g`; the original first)
    /// those the path can still be valid with, record the pick and weight by their number.
    pub fn choose_among(
        &mut self,
        g: GroupId,
        candidates: &[u16],
        rng: &mut Pcg32,
        table: &ProxyTable,
        alive: u64,
    ) {
        if self.len as usize == MAX_CHOICES || self.pick(g.0).is_some() {
            return;
        }
        let owners = &table.owners[g.0 as usize];
        let live = |k: u16| k == 0 || alive >> owners[k as usize - 1] & 1 == 1;
        let n = candidates.iter().filter(|&&k| live(k)).count();
        if n == 0 {
            return;
        }
        let pick = ((rng.next_f32() * n as f32) as usize).min(n - 1);
        let r = candidates
            .iter()
            .copied()
            .filter(|&k| live(k))
            .nth(pick)
            .unwrap_or(0);
        self.groups[self.len as usize] = g.0;
        self.reps[self.len as usize] = r;
        self.len += 1;
        self.weight *= n as f32;
    }

    /// The earlier pick in group `g`, if any.
    #[inline]
    pub(crate) fn pick(&self, g: u32) -> Option<u16> {
        self.iter().find(|&(h, _)| h == g).map(|(_, r)| r)
    }

    /// Whether the full path, whose edit filters matched `matched`, used the representation
    /// that owns it in every group it picked in.
    #[inline]
    pub fn valid(&self, table: &ProxyTable, matched: u64) -> bool {
        self.iter().all(|(g, r)| table.owner(g, matched) == r)
    }

    /// Whether no completion of the path can be valid: it picked a proxy whose filter can no
    /// longer match (`alive`: the filters that still can). Checked as soon as it is decided.
    #[inline]
    pub fn doomed(&self, table: &ProxyTable, alive: u64) -> bool {
        self.iter()
            .any(|(g, r)| r > 0 && alive >> table.owners[g as usize][r as usize - 1] & 1 == 0)
    }

    /// What [`Choices::valid`] asks of a full path's filter matches, as two masks over the
    /// edits: in every group picked in, the picked proxy's owner matched and no proxy before
    /// it, or, for the original, no proxy's owner.
    #[inline]
    pub fn needs(&self, table: &ProxyTable) -> Needs {
        let mut n = Needs {
            forbid: 0,
            require: 0,
            len: self.len,
            weight: self.weight,
        };
        for (g, r) in self.iter() {
            // A representation no edit owns is never valid.
            let (forbid, require) = (table.needs[g as usize])
                .get(r as usize)
                .copied()
                .unwrap_or((1, 1));
            n.forbid |= forbid;
            n.require |= require;
        }
        n
    }

    /// Join two independently sampled sub-paths (SPPM's photon and eye paths): `None` where
    /// they picked differently in a group, else the union with the product of the weights.
    pub fn join(&self, other: &Choices) -> Option<Choices> {
        let mut out = *self;
        for (g, r) in other.iter() {
            match self.iter().find(|&(h, _)| h == g) {
                Some((_, s)) if s != r => return None,
                Some(_) => {}
                None if (out.len as usize) < MAX_CHOICES => {
                    out.groups[out.len as usize] = g;
                    out.reps[out.len as usize] = r;
                    out.len += 1;
                }
                None => return None,
            }
        }
        out.weight = self.weight * other.weight;
        Some(out)
    }
}

/// A path's representation choices as what they need of its filter matches
/// ([`Choices::needs`]), with their weight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Needs {
    /// Edits whose filters must not have matched.
    forbid: u64,
    /// Edits whose filters must have matched.
    require: u64,
    /// Groups picked in.
    len: u8,
    /// The choices' weight.
    pub weight: f32,
}

impl Needs {
    /// Whether the choices are valid for a full path whose filters matched `matched`.
    #[inline]
    pub fn valid(&self, matched: u64) -> bool {
        matched & self.forbid == 0 && matched & self.require == self.require
    }

    /// [`Needs::valid`] where the filters the full path can still match (`alive`, a
    /// superset of those it will have matched) decide it alone: invalid where a required
    /// filter cannot match, valid where none is required and no forbidden one can match.
    #[inline]
    pub fn decided(&self, alive: u64) -> Option<bool> {
        if self.require & !alive != 0 {
            Some(false)
        } else if self.require == 0 && self.forbid & alive == 0 {
            Some(true)
        } else {
            None
        }
    }

    /// The needs of the join of two independently sampled sub-paths' choices (`self` the
    /// light side's): both sides' needs, the product of their weights. Picks that differ in
    /// a group need contradictory matches, so such a join is never valid, as
    /// [`Choices::join`] refuses it. `None` where the two may pick in more than
    /// `MAX_CHOICES` groups together (the join then decides).
    #[inline]
    pub fn join(&self, other: &Needs) -> Option<Needs> {
        ((self.len + other.len) as usize <= MAX_CHOICES).then(|| Needs {
            forbid: self.forbid | other.forbid,
            require: self.require | other.require,
            len: self.len + other.len,
            weight: self.weight * other.weight,
        })
    }
}

impl RenderScene {
    /// A copy of this scene (sharing its geometry) for the proxy and link edits of `edits`:
    /// every enabled proxy edit adds a representation of its object (the object's geometry
    /// placed by the edit's transform), and objects with shadow links are traced through the
    /// top level so that shadow rays can skip them. Only the top level changes.
    pub fn with_edits(&self, edits: &FrameEdits) -> Result<RenderScene, String> {
        let mut out = self.clone();
        let shapes = &self.scene.shapes;
        let mut reps: Vec<Option<Vec<Representation>>> = vec![None; shapes.len()];
        let (mut owners, mut mask) = (vec![vec![]; shapes.len()], 0u64);
        for (i, (name, e)) in edits.edits.iter().enumerate() {
            let FrameEdit::Proxy { object, transform } = e else {
                continue;
            };
            let id = self
                .scene
                .find_object(object)
                .ok_or_else(|| format!("proxy '{name}': unknown object '{object}'"))?;
            let t = Transform::from_matrix(*transform)
                .ok_or_else(|| format!("proxy '{name}': the transform cannot be inverted"))?;
            let mut any = false;
            for (g, _) in shapes.iter().enumerate().filter(|(_, s)| s.object == id) {
                let list = reps[g].get_or_insert_with(|| {
                    self.accel.top_level().group(GroupId(g as u32)).to_vec()
                });
                if list.len() > u8::MAX as usize {
                    return Err(format!("proxy '{name}': too many proxies of '{object}'"));
                }
                let original = &list[0];
                let to_world = match &original.to_world {
                    None => t,
                    Some(o) => t.compose(o),
                };
                list.push(Representation {
                    to_world: Some(to_world),
                    ..original.clone()
                });
                owners[g].push(i as u8);
                any = true;
            }
            if !any {
                return Err(format!("proxy '{name}': '{object}' has no geometry"));
            }
            mask |= 1 << i;
        }
        let table = ProxyTable::new(owners, mask);
        let reps = (reps.into_iter().enumerate())
            .filter_map(|(g, r)| Some((GroupId(g as u32), r?)))
            .collect();
        out.proxies = table;
        out.links = LinkTable::new(edits, self.scene.objects.len());
        let shadowless: Vec<u32> = out.links.all_shadowless().collect();
        let linked = (shapes.iter().enumerate())
            .filter(|(_, s)| shadowless.contains(&s.object.0))
            .map(|(g, _)| GroupId(g as u32));
        // One rebuild of the acceleration levels for every group that changed.
        out.accel.update(reps, linked);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::{Choices, MAX_CHOICES, ProxyTable};
    use pathspace_math::Pcg32;

    /// Random picks in up to `n` of 12 groups, each among an original and two proxies.
    fn random_choices(rng: &mut Pcg32, n: usize) -> Choices {
        let mut c = Choices::new();
        for _ in 0..(rng.next_f32() * (n + 1) as f32) as usize {
            let g = (rng.next_f32() * 12.0) as u32;
            if c.pick(g).is_none() {
                c.groups[c.len as usize] = g;
                c.reps[c.len as usize] = (rng.next_f32() * 3.0) as u16;
                c.len += 1;
                c.weight *= 3.0;
            }
        }
        c
    }

    /// Twelve groups, each with two proxies owned by two of five proxy edits.
    fn twelve_groups() -> ProxyTable {
        ProxyTable::new(
            (0..12u8).map(|g| vec![g % 5, (g + 2) % 5]).collect(),
            0b11111,
        )
    }

    /// Where every proxy of a group has a filter the path can no longer match, the original
    /// is chosen without a pick (none recorded, no number drawn, no weight); with one proxy
    /// still possible the pick is drawn among the two and recorded.
    #[test]
    fn the_original_alone_left_is_chosen_without_a_pick() {
        let table = twelve_groups();
        let rep = pathspace_accel::Representation {
            blas: 0,
            to_world: None,
            object: pathspace_scene::ObjectId(0),
            shape: 0,
        };
        let reps = vec![rep; 3];
        let g = pathspace_accel::GroupId(0);
        // Group 0's proxies belong to edits 0 and 2.
        let mut rng = Pcg32::new(3, 5);
        let mut c = Choices::new();
        assert_eq!(c.choose(g, &reps, &mut rng, &table, 0b11010), 0);
        assert_eq!((c.len, c.weight), (0, 1.0));
        assert_eq!(rng.next_f32(), Pcg32::new(3, 5).next_f32());
        let mut picked = [0; 3];
        for seed in 0..200 {
            let mut c = Choices::new();
            let r = c.choose(g, &reps, &mut Pcg32::new(seed, 5), &table, 0b00100);
            assert_eq!((c.len, c.weight, c.pick(0)), (1, 2.0, Some(r)));
            picked[r as usize] += 1;
        }
        // The original and the proxy of edit 2 (representation 2), never that of edit 0.
        assert!(
            picked[0] > 60 && picked[1] == 0 && picked[2] > 60,
            "{picked:?}"
        );
    }

    /// A join's needs say what its validity says, for every match: for the picks of one path,
    /// of two that join, and of two that pick differently in a group (never valid).
    #[test]
    fn needs_agree_with_validity_and_the_join() {
        let table = twelve_groups();
        let mut rng = Pcg32::new(7, 1);
        let (mut joined, mut refused, mut valid) = (0, 0, 0);
        for _ in 0..20_000 {
            let (a, b) = (
                random_choices(&mut rng, MAX_CHOICES / 2),
                random_choices(&mut rng, MAX_CHOICES / 2),
            );
            let (na, nb) = (a.needs(&table), b.needs(&table));
            let both = na.join(&nb).expect("at most MAX_CHOICES groups");
            for matched in 0..32u64 {
                assert_eq!(na.valid(matched), a.valid(&table, matched));
                match a.join(&b) {
                    Some(j) => {
                        assert_eq!(both.valid(matched), j.valid(&table, matched));
                        assert_eq!(both.weight, j.weight);
                        valid += both.valid(matched) as u32;
                    }
                    None => assert!(!both.valid(matched)),
                }
            }
            match a.join(&b) {
                Some(_) => joined += 1,
                None => refused += 1,
            }
        }
        // Every case occurs often, so the test can fail.
        assert!(
            joined > 1000 && refused > 1000 && valid > 1000,
            "{joined} {refused} {valid}"
        );
        // Too many groups together: the join decides.
        let full = random_choices(&mut rng, 0);
        let mut many = full;
        for g in 0..MAX_CHOICES as u32 {
            many.groups[g as usize] = g;
        }
        many.len = MAX_CHOICES as u8;
        assert!(many.needs(&table).join(&b_one(&table)).is_none());
        assert!(full.needs(&table).join(&many.needs(&table)).is_some());
    }

    /// Where `decided` answers, validity is the same for every match within the filters
    /// still alive; it answers both ways often, and often leaves it undecided.
    #[test]
    fn decided_agrees_with_every_match_within_alive() {
        let table = twelve_groups();
        let mut rng = Pcg32::new(11, 3);
        let mut seen = [0u32; 3];
        for _ in 0..5_000 {
            let needs = random_choices(&mut rng, MAX_CHOICES).needs(&table);
            let alive = (rng.next_f32() * 32.0) as u64;
            let answer = needs.decided(alive);
            seen[answer.map_or(2, |b| b as usize)] += 1;
            // Every subset of `alive`, the empty match included.
            let mut matched = alive;
            loop {
                if let Some(b) = answer {
                    assert_eq!(b, needs.valid(matched), "{needs:?} {alive:b} {matched:b}");
                }
                if matched == 0 {
                    break;
                }
                matched = (matched - 1) & alive;
            }
            if answer.is_none() {
                // Undecided: the empty match is invalid, or a forbidden filter is alive.
                assert!(
                    !needs.valid(0) || alive & needs.forbid != 0,
                    "{needs:?} {alive:b}"
                );
            }
        }
        assert!(seen.iter().all(|&n| n > 200), "{seen:?}");
    }

    /// The needs of one pick of the original in group 11.
    fn b_one(table: &ProxyTable) -> super::Needs {
        let mut c = Choices::new();
        c.groups[0] = 11;
        c.len = 1;
        c.needs(table)
    }
}
