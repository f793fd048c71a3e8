//! Cost of one matcher step for a set of 8 compiled filters (target: at most 20 ns), and of
//! compiling that set.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_paths::{Direction, Event, FilterSet, Kind, NO_OBJECT, Names, Token, parse};
use std::hint::black_box;

const FILTERS: [&str; 8] = [
    "L_key S^T_glass S^T_glass X@P",
    "L S+ D E",
    "L D E",
    "L D D+ E",
    "X@P S^R_mirror E",
    "L_key [DG]^R+ E",
    "L X* G^R_floor E",
    "L_fill S^T_glass{2,4} D_floor",
];

fn names() -> Names {
    Names::new(
        ["key", "fill", "glass", "floor", "mirror", "wall", "bunny"]
            .map(String::from)
            .to_vec(),
        vec!["P".into()],
    )
}

/// A small xorshift generator (the bench needs no statistical quality).
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 32) as u32
    }
}

/// Paths shaped like real light paths: a light, 1 to 7 scattering vertices, the eye.
fn paths(n: usize) -> Vec<Token> {
    let mut rng = XorShift(0x853c_49e6_748f_ea9b);
    let mut out = vec![];
    for _ in 0..n {
        out.push(Token::new(Kind::L, Event::None, rng.next() % 2));
        for _ in 0..1 + rng.next() % 7 {
            let kind = [Kind::D, Kind::G, Kind::S][(rng.next() % 3) as usize];
            let event = if rng.next().is_multiple_of(3) {
                Event::T
            } else {
                Event::R
            };
            out.push(Token::new(kind, event, rng.next() % 7));
        }
        out.push(Token::new(Kind::E, Event::None, NO_OBJECT));
    }
    out
}

fn matcher(c: &mut Criterion) {
    let n = names();
    let patterns: Vec<_> = FILTERS.iter().map(|f| parse(f, &n).unwrap()).collect();
    let set = FilterSet::compile(&patterns).unwrap();
    let tokens = paths(10_000);
    let mut g = c.benchmark_group("matcher");
    g.throughput(Throughput::Elements(tokens.len() as u64));
    g.bench_function("step_8_filters", |b| {
        b.iter(|| {
            let mut s = set.start(Direction::FromLight);
            let mut hits = 0u64;
            for &t in &tokens {
                s = set.step_with(Direction::FromLight, s, t, |r| {
                    (t.object() + r).is_multiple_of(3)
                });
                hits += set.completed(Direction::FromLight, s).count_ones() as u64;
                if t.kind() == Kind::E {
                    s = set.start(Direction::FromLight);
                }
            }
            black_box(hits)
        })
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("compile_8_filters", |b| {
        b.iter(|| FilterSet::compile(black_box(&patterns)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, matcher);
criterion_main!(benches);
