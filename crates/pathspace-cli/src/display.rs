//! `--display-server HOST:PORT`: streams the image being rendered to tev over its TCP protocol
//! (as pbrt-v4's `--display-server` does). Each packet is a little-endian `u32` length (the
//! whole packet, length included), a type byte and its fields; strings end with a NUL. A frame
//! is created once (`CreateImage`, type 4: grab focus, name, width, height, channel count and
//! names), then its changed tiles are sent a few times a second (`UpdateImageV3`, type 6: grab
//! focus, name, channel count and names, x, y, width, height, per-channel `i64` offsets and
//! strides into the interleaved `f32` data that follows).

use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// Edge of the tiles compared and sent.
pub const TILE: usize = 64;
/// Least time between two updates.
pub const UPDATE_INTERVAL: Duration = Duration::from_millis(250);

/// Packet types of tev's protocol.
const CREATE_IMAGE: u8 = 4;
const UPDATE_IMAGE_V3: u8 = 6;

/// A tev packet under construction.
#[derive(Default)]
pub struct Packet(Vec<u8>);

impl Packet {
    fn new(kind: u8) -> Self {
        let mut p = Packet(vec![0; 4]);
        p.0.push(kind);
        p
    }
    fn flag(&mut self, b: bool) -> &mut Self {
        self.0.push(b as u8);
        self
    }
    fn text(&mut self, s: &str) -> &mut Self {
        // tev reads strings up to a NUL: one inside would cut the name short.
        self.0.extend(s.bytes().filter(|&b| b != 0));
        self.0.push(0);
        self
    }
    fn i32(&mut self, v: i32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn i64(&mut self, v: i64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn f32(&mut self, v: f32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn finish(mut self) -> Vec<u8> {
        let n = self.0.len() as u32;
        self.0[..4].copy_from_slice(&n.to_le_bytes());
        self.0
    }
}

/// One frame shown in tev: its channels (planar, row-major) as last sent.
pub struct Display {
    stream: Option<TcpStream>,
    address: String,
    name: String,
    width: usize,
    height: usize,
    channels: Vec<String>,
    sent: Vec<Vec<f32>>,
    last: Option<Instant>,
}

impl Display {
    /// Connect to tev at `address` and create image `name` with `channels`. A display that
    /// cannot be reached is a warning: the render goes on without it.
    pub fn connect(
        address: &str,
        name: &str,
        (width, height): (usize, usize),
        channels: Vec<String>,
    ) -> Self {
        let stream = match TcpStream::connect(address) {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("warning: --display-server {address}: {e}; rendering without it");
                None
            }
        };
        let mut d = Self {
            stream,
            address: address.to_string(),
            name: name.to_string(),
            width,
            height,
            sent: vec![vec![f32::NAN; width * height]; channels.len()],
            channels,
            last: None,
        };
        let mut p = Packet::new(CREATE_IMAGE);
        p.flag(true)
            .text(name)
            .i32(width as i32)
            .i32(height as i32)
            .i32(d.channels.len() as i32);
        for c in d.channels.clone() {
            p.text(&c);
        }
        d.send(p.finish());
        d
    }

    fn send(&mut self, bytes: Vec<u8>) {
        if let Some(s) = &mut self.stream
            && let Err(e) = s.write_all(&bytes)
        {
            eprintln!(
                "warning: --display-server {}: {e}; rendering without it",
                self.address
            );
            self.stream = None;
        }
    }

    /// Whether an update is due (always when `last`, else at most every
    /// [`UPDATE_INTERVAL`]).
    pub fn due(&self, last: bool) -> bool {
        self.stream.is_some() && (last || self.last.is_none_or(|t| t.elapsed() >= UPDATE_INTERVAL))
    }

    /// Send the tiles of `planes` (one per channel named in `names`, a subset of the image's
    /// channels) that changed since they were last sent.
    pub fn update(&mut self, names: &[&str], planes: &[&[f32]]) {
        let (w, h) = (self.width, self.height);
        let index: Vec<usize> = (names.iter())
            .filter_map(|n| self.channels.iter().position(|c| c == n))
            .collect();
        if index.len() != names.len() {
            return;
        }
        for ty in (0..h).step_by(TILE) {
            for tx in (0..w).step_by(TILE) {
                let (tw, th) = (TILE.min(w - tx), TILE.min(h - ty));
                let pixels =
                    || (ty..ty + th).flat_map(move |y| (tx..tx + tw).map(move |x| y * w + x));
                let changed = (index.iter().zip(planes)).any(|(&c, plane)| {
                    pixels().any(|i| plane[i].to_bits() != self.sent[c][i].to_bits())
                });
                if !changed {
                    continue;
                }
                let n = names.len();
                let mut p = Packet::new(UPDATE_IMAGE_V3);
                p.flag(false).text(&self.name).i32(n as i32);
                for name in names {
                    p.text(name);
                }
                p.i32(tx as i32)
                    .i32(ty as i32)
                    .i32(tw as i32)
                    .i32(th as i32);
                for c in 0..n {
                    p.i64(c as i64);
                }
                for _ in 0..n {
                    p.i64(n as i64);
                }
                for i in pixels() {
                    for plane in planes {
                        p.f32(plane[i]);
                    }
                }
                for (&c, plane) in index.iter().zip(planes) {
                    for i in pixels() {
                        self.sent[c][i] = plane[i];
                    }
                }
                self.send(p.finish());
            }
        }
        self.last = Some(Instant::now());
    }
}
