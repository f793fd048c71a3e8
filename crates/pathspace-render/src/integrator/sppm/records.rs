//! Path records: the light sub-paths of recent photon passes, kept for selection and
//! visualization (paper §4.2: the user's region bins the photons that land in it by class).
//!
//! Storage is structure-of-arrays per iteration (a [`RecordBlock`]): one entry per vertex —
//! position, the power arriving there, its token, and whether a photon was deposited there —
//! and one offset per path. A *record* is a vertex where the photon landed (a diffuse or glossy
//! vertex); its token prefix and the positions before it are the path's earlier vertices, so
//! prefixes are shared, not copied. Blocks are dropped oldest first to stay within a byte budget.

use pathspace_math::{Rgb, Vec3};
use pathspace_paths::Token;
use pathspace_scene::ObjectId;
use std::collections::VecDeque;

/// Vertex flag: a photon was deposited at this vertex (it is a record).
pub const LANDED: u8 = 1;

/// The light sub-paths of one photon pass.
#[derive(Clone, Debug, Default)]
pub struct RecordBlock {
    /// Iteration that traced them.
    pub iteration: u32,
    /// Photons emitted that the block stands for (recorded or not); flux = power / emitted.
    pub emitted: u64,
    path_start: Vec<u32>,
    position: Vec<Vec3>,
    power: Vec<Rgb>,
    token: Vec<Token>,
    flags: Vec<u8>,
    records: usize,
}

/// One recorded photon landing.
#[derive(Clone, Copy, Debug)]
pub struct Record<'a> {
    /// Where it landed.
    pub position: Vec3,
    /// Power arriving there (divide by [`PathRecords::emitted`] for flux).
    pub power: Rgb,
    /// Object it landed on.
    pub object: ObjectId,
    /// Tokens of the vertices before the landing, light first (`L`, then each scattering).
    pub prefix: &'a [Token],
    /// Positions of those vertices, parallel to `prefix`.
    pub vertices: &'a [Vec3],
}

/// Bytes one vertex takes in a block.
const VERTEX_BYTES: usize = 12 + 12 + 4 + 1;

impl RecordBlock {
    /// An empty block for `iteration`.
    pub fn new(iteration: u32) -> Self {
        Self {
            iteration,
            path_start: vec![0],
            ..Default::default()
        }
    }

    /// Append one path: per vertex (position, power arriving, token, flags). The last vertex's
    /// token names only its object (the path ended there). Paths without a landing are skipped.
    pub fn push_path(&mut self, vertices: &[Vec3], powers: &[Rgb], tokens: &[Token], landed: u64) {
        let n = vertices.len().min(64);
        if landed == 0 || n == 0 {
            return;
        }
        self.position.extend_from_slice(&vertices[..n]);
        self.power.extend_from_slice(&powers[..n]);
        self.token.extend_from_slice(&tokens[..n]);
        self.flags
            .extend((0..n).map(|i| if landed >> i & 1 == 1 { LANDED } else { 0 }));
        self.records += (landed & (u64::MAX >> (64 - n))).count_ones() as usize;
        self.path_start.push(self.position.len() as u32);
    }

    /// An empty block with room for as many vertices and paths as `like` holds, and an
    /// eighth more. A pass's blocks are filled in one go: grown from nothing, each array
    /// doubled its way to its size, and every step copied it into fresh memory, whose first
    /// touch (a page fault, 2–3 µs a page on a virtual machine) cost more than the copy.
    pub fn with_room_of(like: &RecordBlock) -> Self {
        let room = |n: usize| n + n / 8;
        let vertices = room(like.position.len());
        let mut path_start = Vec::with_capacity(room(like.path_start.len()));
        path_start.push(0);
        Self {
            path_start,
            position: Vec::with_capacity(vertices),
            power: Vec::with_capacity(vertices),
            token: Vec::with_capacity(vertices),
            flags: Vec::with_capacity(vertices),
            ..Default::default()
        }
    }

    /// Empty the block for reuse by `iteration`, standing for `emitted` photons; the storage
    /// is kept.
    pub fn reset(&mut self, iteration: u32, emitted: u64) {
        self.iteration = iteration;
        self.emitted = emitted;
        self.path_start.clear();
        self.path_start.push(0);
        self.position.clear();
        self.power.clear();
        self.token.clear();
        self.flags.clear();
        self.records = 0;
    }

    /// Append all paths of `other` (a later part of the same pass).
    pub fn append(&mut self, other: &RecordBlock) {
        let base = self.position.len() as u32;
        self.position.extend_from_slice(&other.position);
        self.power.extend_from_slice(&other.power);
        self.token.extend_from_slice(&other.token);
        self.flags.extend_from_slice(&other.flags);
        self.path_start
            .extend(other.path_start[1..].iter().map(|s| s + base));
        self.records += other.records;
        self.emitted += other.emitted;
    }

    /// Paths held.
    pub fn paths(&self) -> usize {
        self.path_start.len().saturating_sub(1)
    }

    /// Records (landings) held.
    pub fn records(&self) -> usize {
        self.records
    }

    /// Memory taken by the arrays.
    pub fn bytes(&self) -> usize {
        self.position.len() * VERTEX_BYTES + self.path_start.len() * 4
    }

    /// The vertices of path `i`: positions, powers, tokens, flags.
    pub fn path(&self, i: usize) -> (&[Vec3], &[Rgb], &[Token], &[u8]) {
        let (a, b) = (self.path_start[i] as usize, self.path_start[i + 1] as usize);
        (
            &self.position[a..b],
            &self.power[a..b],
            &self.token[a..b],
            &self.flags[a..b],
        )
    }

    /// Every record of the block.
    pub fn iter(&self) -> impl Iterator<Item = Record<'_>> {
        (0..self.paths()).flat_map(move |i| {
            let (pos, pow, tok, fl) = self.path(i);
            (0..pos.len())
                .filter(move |&v| fl[v] & LANDED != 0)
                .map(move |v| Record {
                    position: pos[v],
                    power: pow[v],
                    object: ObjectId(tok[v].object()),
                    prefix: &tok[..v],
                    vertices: &pos[..v],
                })
        })
    }
}

/// Records of the most recent photon passes within a memory budget. A pass is stored as
/// several blocks (one per photon chunk); the oldest blocks go first.
#[derive(Clone, Debug)]
pub struct PathRecords {
    blocks: VecDeque<RecordBlock>,
    budget: usize,
    last_pass: usize,
    /// The storage of the blocks the last pass pushed out (emptied), for the next pass's
    /// blocks: a budget smaller than a pass drops most of every pass, and allocating those
    /// blocks anew each pass cost copies and page faults.
    spare: Vec<RecordBlock>,
}

impl PathRecords {
    /// Keep at most `budget` bytes.
    pub fn new(budget: usize) -> Self {
        Self {
            blocks: VecDeque::new(),
            budget,
            last_pass: 0,
            spare: vec![],
        }
    }

    /// The byte budget.
    pub fn budget(&self) -> usize {
        self.budget
    }

    /// Add the newest pass, dropping the oldest blocks while over budget (the storage of as
    /// many as the pass has blocks is kept for the next one).
    pub fn push(&mut self, pass: Vec<RecordBlock>) {
        self.last_pass = pass.iter().map(|b| b.bytes()).sum();
        let keep = pass.len();
        self.blocks.extend(pass);
        while self.blocks.len() > 1 && self.bytes() > self.budget {
            let mut b = self.blocks.pop_front().expect("more than one");
            if self.spare.len() < keep {
                b.reset(0, 0);
                self.spare.push(b);
            }
        }
    }

    /// Blocks for a pass of `n` of them, as large as the last one: the storage of blocks
    /// already dropped, then of the oldest blocks that would be dropped to make room for it
    /// (emptied), and the rest new blocks with room for what the last pass's blocks held
    /// ([`RecordBlock::with_room_of`]; none while no pass is held).
    pub fn take_spare(&mut self, n: usize) -> Vec<RecordBlock> {
        let mut spare = std::mem::take(&mut self.spare);
        spare.truncate(n);
        while spare.len() < n
            && !self.blocks.is_empty()
            && self.bytes() + self.last_pass > self.budget
        {
            let mut b = self.blocks.pop_front().expect("not empty");
            b.reset(0, 0);
            spare.push(b);
        }
        // The last pass's blocks, in the order its chunks filled them.
        let last = self.blocks.len().saturating_sub(n);
        let fresh = (self.blocks.range(last..).skip(spare.len()))
            .map(RecordBlock::with_room_of)
            .collect::<Vec<_>>();
        spare.extend(fresh);
        spare
    }

    /// Drop everything.
    pub fn clear(&mut self) {
        self.blocks.clear();
        self.spare.clear();
    }

    /// The retained passes, oldest first.
    pub fn blocks(&self) -> impl Iterator<Item = &RecordBlock> {
        self.blocks.iter()
    }

    /// Photons emitted over the retained passes.
    pub fn emitted(&self) -> u64 {
        self.blocks.iter().map(|b| b.emitted).sum()
    }

    /// Records held.
    pub fn len(&self) -> usize {
        self.blocks.iter().map(|b| b.records).sum()
    }

    /// True when none are held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Memory taken.
    pub fn bytes(&self) -> usize {
        self.blocks.iter().map(|b| b.bytes()).sum()
    }

    /// Average memory per record (0 when empty).
    pub fn bytes_per_record(&self) -> f64 {
        let n = self.len();
        if n == 0 {
            0.0
        } else {
            self.bytes() as f64 / n as f64
        }
    }

    /// Every retained record, oldest pass first.
    pub fn iter(&self) -> impl Iterator<Item = Record<'_>> {
        self.blocks.iter().flat_map(|b| b.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_paths::{Event, Kind};

    fn block(iteration: u32, paths: usize) -> RecordBlock {
        let mut b = RecordBlock::new(iteration);
        let t = [
            Token::new(Kind::L, Event::None, 0),
            Token::new(Kind::S, Event::T, 1),
            Token::new(Kind::D, Event::None, 2),
        ];
        let v = [Vec3::X, Vec3::Y, Vec3::Z];
        let p = [Rgb::ONE; 3];
        for _ in 0..paths {
            b.push_path(&v, &p, &t, 0b100);
        }
        b.emitted = paths as u64;
        b
    }

    #[test]
    fn records_expose_their_prefix_and_vertices() {
        let b = block(0, 2);
        assert_eq!(b.records(), 2);
        let r: Vec<_> = b.iter().collect();
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].position, Vec3::Z);
        assert_eq!(r[0].object, ObjectId(2));
        assert_eq!(r[0].prefix.len(), 2);
        assert_eq!(r[0].vertices, &[Vec3::X, Vec3::Y]);
        // Paths that never landed take no space.
        let mut e = RecordBlock::new(0);
        e.push_path(&[Vec3::X], &[Rgb::ONE], &[Token(0)], 0);
        assert_eq!((e.paths(), e.bytes()), (0, 4));
    }

    #[test]
    fn the_budget_drops_oldest_passes_first() {
        let one = block(0, 100).bytes();
        let mut r = PathRecords::new(2 * one + one / 2);
        for it in 0..5 {
            r.push(vec![block(it, 100)]);
        }
        let its: Vec<u32> = r.blocks().map(|b| b.iteration).collect();
        assert_eq!(its, vec![3, 4]);
        assert!(r.bytes() <= r.budget());
        assert_eq!(r.emitted(), 200);
        // Three vertices and one path offset per record.
        assert!((r.bytes_per_record() - (3 * VERTEX_BYTES + 4) as f64).abs() < 0.1);
        // Making room for the next pass hands back the storage of the block the last pass
        // pushed out, then the oldest block's.
        let spare = r.take_spare(16);
        assert_eq!(spare.len(), 2);
        assert!(spare.iter().all(|b| (b.paths(), b.emitted) == (0, 0)));
        assert!(spare[0].position.capacity() >= 300);
        assert_eq!(r.blocks().next().map(|b| b.iteration), Some(4));
    }

    /// While the budget holds every pass, the blocks for the next one are new, one per block
    /// of the last pass, each with room for what that block held (so that filling it
    /// reallocates nothing); once over budget, the oldest blocks are recycled first.
    #[test]
    fn new_blocks_have_room_for_what_the_last_pass_held() {
        let mut r = PathRecords::new(usize::MAX);
        assert!(r.take_spare(4).is_empty());
        r.push(vec![block(0, 7)]);
        r.push((1..=4).map(|k| block(1, 10 * k)).collect());
        let spare = r.take_spare(4);
        assert_eq!(spare.len(), 4);
        for (k, b) in (1..).zip(&spare) {
            assert_eq!((b.paths(), b.records(), b.bytes()), (0, 0, 4));
            // Three vertices per path.
            assert!(b.position.capacity() >= 30 * k && b.flags.capacity() >= 30 * k);
            assert!(b.path_start.capacity() > 10 * k);
        }
        assert_eq!(
            r.blocks().count(),
            5,
            "nothing is dropped while within budget"
        );
        // Room for two passes like the last: the oldest block is recycled, three are new.
        let pass: Vec<_> = (1..=4).map(|k| block(1, 10 * k)).collect();
        let mut r = PathRecords::new(2 * pass.iter().map(RecordBlock::bytes).sum::<usize>());
        r.push(vec![block(0, 7)]);
        r.push(pass);
        let spare = r.take_spare(4);
        assert_eq!(spare.len(), 4);
        assert_eq!(r.blocks().count(), 4);
        assert!(spare[1].position.capacity() >= 60 && spare[3].position.capacity() >= 120);
    }

    #[test]
    fn appending_keeps_offsets() {
        let mut a = block(0, 1);
        a.append(&block(0, 2));
        assert_eq!((a.paths(), a.records(), a.emitted), (3, 3, 3));
        assert!(
            a.iter()
                .all(|r| r.position == Vec3::Z && r.prefix.len() == 2)
        );
    }
}
