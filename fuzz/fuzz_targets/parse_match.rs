//! Parse, compile and step: the first line is a pattern, the remaining bytes are path tokens.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pathspace_paths::{Direction, Event, FilterSet, Kind, Names, Token, parse};

fuzz_target!(|data: &[u8]| {
    let split = data.iter().position(|&b| b == b'\n').unwrap_or(data.len());
    let Ok(text) = std::str::from_utf8(&data[..split]) else { return };
    let names = Names::permissive();
    let Ok(p) = parse(text, &names) else { return };
    let Ok(set) = FilterSet::compile(&[p]) else { return };
    let tokens: Vec<Token> = data[split..]
        .iter()
        .map(|b| Token::new(Kind::ALL[(b % 5) as usize], [Event::None, Event::R, Event::T][(b / 5 % 3) as usize], (b / 15) as u32))
        .collect();
    for dir in [Direction::FromLight, Direction::FromEye] {
        let mut s = set.start(dir);
        for &t in &tokens {
            s = set.step_with(dir, s, t, |r| r % 2 == 0);
            let _ = set.status(dir, s, 0);
        }
    }
});
