//! Check that a PNG is a real rendering and not a blank frame: it must decode, and no single colour may
//! cover more than 95 % of the pixels, and it must have at least 200 distinct colours (a rendered scene
//! with text has thousands; a black frame or a cleared window has one). Used by `scripts/screenshot.sh`.
//!
//! Run: `cargo run --example png_check -- docs/screenshot.png`

use std::collections::HashMap;
use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: png_check FILE.png");
        return ExitCode::from(2);
    };
    let img = match image::open(&path) {
        Ok(i) => i.to_rgb8(),
        Err(e) => {
            eprintln!("{path}: not a readable image: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut counts: HashMap<[u8; 3], u64> = HashMap::new();
    for p in img.pixels() {
        *counts.entry(p.0).or_default() += 1;
    }
    let total = u64::from(img.width()) * u64::from(img.height());
    let (top, n_top) = counts
        .iter()
        .max_by_key(|(_, n)| **n)
        .map_or(([0; 3], 0), |(c, n)| (*c, *n));
    let share = n_top as f64 / total.max(1) as f64;
    println!(
        "{path}: {}x{} px, {} distinct colours, most common {:?} covers {:.1} %",
        img.width(),
        img.height(),
        counts.len(),
        top,
        100.0 * share
    );
    if total == 0 || counts.len() < 200 || share > 0.95 {
        eprintln!("{path}: looks blank (single colour or almost): not a rendered scene");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
