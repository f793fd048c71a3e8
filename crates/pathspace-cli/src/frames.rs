//! Frame lists of `--frames`: `A..B`, and the integer range expressions of Open Job Description
//! (2023-09 template schemas, §3.4.1.1.1) that Deadline also uses: comma-separated items, each
//! `N`, `A-B` or `A-B:STEP` (inclusive, whitespace allowed), e.g. `1-10` or `1,3,7-20:2`.

/// Most frames one `--frames` list may name.
pub const MAX_FRAMES: usize = 1 << 20;

/// A parsed frame list (a newtype, so that clap takes it as one value).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameList(pub Vec<u32>);

/// [`parse_frame_list`] for clap.
pub fn frame_list(s: &str) -> Result<FrameList, String> {
    parse_frame_list(s).map(FrameList)
}

/// The frames of `s`, ascending. Ranges may not run backwards or overlap (as in Open Job
/// Description), steps are positive, and frame numbers are 0 or more.
pub fn parse_frame_list(s: &str) -> Result<Vec<u32>, String> {
    let number = |t: &str, what: &str| -> Result<i64, String> {
        t.trim().parse::<i64>().map_err(|_| {
            format!(
                "--frames '{s}': expected {what} (an integer), found '{}'",
                t.trim()
            )
        })
    };
    let mut frames: Vec<i64> = vec![];
    if let Some((a, b)) = s.split_once("..") {
        push_range(
            s,
            &mut frames,
            number(a, "A of A..B")?,
            number(b, "B of A..B")?,
            1,
        )?;
    } else {
        for item in s.split(',') {
            let item = item.trim();
            let (range, step) = match item.split_once(':') {
                Some((r, st)) => (r, number(st, "a step")?),
                None => (item, 1),
            };
            // The '-' between the bounds is the first one after a digit (bounds may be negative).
            let dash = (range.char_indices().skip(1))
                .find(|&(i, c)| {
                    c == '-'
                        && range[..i]
                            .trim_end()
                            .ends_with(|d: char| d.is_ascii_digit())
                })
                .map(|(i, _)| i);
            let (a, b) = match dash {
                Some(i) => (
                    number(&range[..i], "a range start")?,
                    number(&range[i + 1..], "a range end")?,
                ),
                None if item.contains(':') => {
                    return Err(format!(
                        "--frames '{s}': a step needs a range A-B:STEP, found '{item}'"
                    ));
                }
                None => {
                    let n = number(range, "a frame number")?;
                    (n, n)
                }
            };
            push_range(s, &mut frames, a, b, step)?;
        }
    }
    frames.sort_unstable();
    if let Some(w) = frames.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("--frames '{s}': frame {} is listed twice", w[0]));
    }
    frames
        .into_iter()
        .map(|f| {
            u32::try_from(f).map_err(|_| {
                format!(
                    "--frames '{s}': frame {f} is out of range (frame numbers are 0 to {})",
                    u32::MAX
                )
            })
        })
        .collect()
}

fn push_range(s: &str, frames: &mut Vec<i64>, a: i64, b: i64, step: i64) -> Result<(), String> {
    if step <= 0 {
        return Err(format!(
            "--frames '{s}': the step must be positive, found {step}"
        ));
    }
    if a > b {
        return Err(format!(
            "--frames '{s}': the range {a}-{b} is empty (it runs backwards: its start exceeds its end)"
        ));
    }
    let n = ((b - a) / step + 1) as usize;
    if frames.len() + n > MAX_FRAMES {
        return Err(format!("--frames '{s}': more than {MAX_FRAMES} frames"));
    }
    frames.extend((0..n as i64).map(|k| a + k * step));
    Ok(())
}

/// Arguments of `pathspace frames`.
#[derive(clap::Args, Debug)]
pub struct FramesArgs {
    /// A frame list, as `render --frames` takes it.
    #[arg(value_parser = frame_list, allow_hyphen_values = true)]
    pub frames: FrameList,
    /// Frames per chunk (a farm task renders one chunk).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub chunk_size: u32,
    /// Print the frames of this chunk (0-based) as a list `render --frames` takes.
    #[arg(long, conflicts_with = "count")]
    pub chunk: Option<u64>,
    /// Print the number of chunks.
    #[arg(long)]
    pub count: bool,
}

/// `pathspace frames`: the chunks a farm splits a frame list into (used by
/// `farm/slurm/pathspace-array.sh`). Without `--chunk` or `--count`, prints every frame.
pub fn run(a: FramesArgs) -> anyhow::Result<()> {
    let chunks: Vec<&[u32]> = a.frames.0.chunks(a.chunk_size as usize).collect();
    let list = |c: &[u32]| c.iter().map(u32::to_string).collect::<Vec<_>>().join(",");
    match a.chunk {
        _ if a.count => println!("{}", chunks.len()),
        Some(k) => match chunks.get(k as usize) {
            Some(c) => println!("{}", list(c)),
            None => anyhow::bail!(
                "--chunk {k}: the list has {} chunks of up to {} frames (0 to {}); no chunk {k}",
                chunks.len(),
                a.chunk_size,
                chunks.len() - 1
            ),
        },
        None => println!("{}", list(&a.frames.0)),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_frame_list as p;

    #[test]
    fn ranges_lists_and_steps_expand_in_order() {
        assert_eq!(p("1..4").unwrap(), [1, 2, 3, 4]);
        assert_eq!(p("1-4").unwrap(), [1, 2, 3, 4]);
        assert_eq!(p("7").unwrap(), [7]);
        assert_eq!(p("1,3,7-20:2").unwrap(), [1, 3, 7, 9, 11, 13, 15, 17, 19]);
        assert_eq!(p(" 5 - 6 , 0 ").unwrap(), [0, 5, 6]);
        assert_eq!(p("10-12,1-2").unwrap(), [1, 2, 10, 11, 12]);
        assert_eq!(p("0-9:5").unwrap(), [0, 5]);
    }

    #[test]
    fn bad_lists_say_what_is_wrong() {
        for (s, want) in [
            ("4-1", "backwards"),
            ("4..1", "backwards"),
            ("1-5,3", "listed twice"),
            ("1-5:0", "step must be positive"),
            ("1-5:-2", "step must be positive"),
            ("-3--1", "out of range"),
            ("a-b", "expected a frame number"),
            ("1,,2", "expected a frame number"),
            ("3:2", "needs a range"),
            ("", "expected a frame number"),
            ("0-99999999", "more than"),
        ] {
            let e = p(s).unwrap_err();
            assert!(e.contains(want), "{s}: {e}");
        }
    }
}
