//! Starts for `stripes period` read from a file or standard input, bounded.

use anyhow::{Context, Result, bail};
use std::path::Path;

/// The most starts `stripes period` takes, by count or from a file: a million loops take about
/// 25 s on two cores and print about 400 MB of JSON.
pub const MAX_PERIOD_STARTS: usize = 1_000_000;

/// The longest line of a starts file: a number in full is under 30 characters.
pub const MAX_START_LINE: usize = 200;

/// Starts read from a file or standard input as a stream: a JSON array, or one number a line
/// (blank lines and `#` comments skipped). Nothing is read past [`MAX_PERIOD_STARTS`] starts or
/// past a line longer than [`MAX_START_LINE`] (`/dev/zero` is refused at its first line), and
/// errors name the source and the line.
pub fn read_starts(path: &Path) -> Result<Vec<f64>> {
    use std::io::{BufRead, Read};
    let (name, source): (String, Box<dyn Read>) = if path == Path::new("-") {
        ("standard input".to_string(), Box::new(std::io::stdin()))
    } else {
        let f = std::fs::File::open(path)
            .with_context(|| format!("reading starts from {}", path.display()))?;
        (path.display().to_string(), Box::new(f))
    };
    let mut reader = std::io::BufReader::new(source);
    let read_err = |e: std::io::Error| anyhow::anyhow!("--y0-file {name}: {e}");
    // Skip leading white space to see which form the file takes.
    let first = loop {
        let buf = reader.fill_buf().map_err(read_err)?;
        match buf.iter().position(|b| !b.is_ascii_whitespace()) {
            Some(i) => {
                let b = buf[i];
                reader.consume(i);
                break Some(b);
            }
            None if buf.is_empty() => break None,
            None => {
                let n = buf.len();
                reader.consume(n);
            }
        }
    };
    let too_many = || {
        anyhow::anyhow!(
            "--y0-file {name}: more than {MAX_PERIOD_STARTS} starts (the most a period run takes)"
        )
    };
    if first == Some(b'[') {
        // Each start takes at least two bytes ("0,"), so a longer array holds too many.
        let cap = 40 * MAX_PERIOD_STARTS as u64;
        let mut bytes = Vec::new();
        reader
            .take(cap + 1)
            .read_to_end(&mut bytes)
            .map_err(read_err)?;
        if bytes.len() as u64 > cap {
            return Err(too_many());
        }
        let v: Vec<f64> = serde_json::from_slice(&bytes)
            .with_context(|| format!("--y0-file {name}: not a JSON array of numbers"))?;
        if v.len() > MAX_PERIOD_STARTS {
            return Err(too_many());
        }
        return Ok(v);
    }
    let mut out = Vec::new();
    let mut buf = Vec::new();
    for line_no in 1.. {
        buf.clear();
        let n = (&mut reader)
            .take(MAX_START_LINE as u64 + 1)
            .read_until(b'\n', &mut buf)
            .map_err(read_err)?;
        if n == 0 {
            break;
        }
        if buf.len() > MAX_START_LINE && buf.last() != Some(&b'\n') {
            bail!(
                "--y0-file {name}, line {line_no}: longer than {MAX_START_LINE} characters, not a start"
            );
        }
        let text = std::str::from_utf8(&buf)
            .map_err(|_| anyhow::anyhow!("--y0-file {name}, line {line_no}: not text (UTF-8)"))?;
        // A `#` starts a comment, on a line of its own or after the start (`0.3 # note`).
        let t = text.split('#').next().unwrap_or_default().trim();
        if t.is_empty() {
            continue;
        }
        let shown: String = t.chars().take(40).collect();
        let v: f64 = t.parse().map_err(|_| {
            anyhow::anyhow!("--y0-file {name}, line {line_no}: {shown:?} is not a number")
        })?;
        out.push(v);
        if out.len() > MAX_PERIOD_STARTS {
            return Err(too_many());
        }
    }
    if out.is_empty() {
        bail!("--y0-file {name}: no starts");
    }
    Ok(out)
}
