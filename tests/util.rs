//! Atomic writes and list parsing used by the CLI.

use impact_map::util::{parse_list, write_atomic, write_png_rgb};

#[test]
fn write_atomic_replaces_the_file_and_leaves_no_temporary() {
    let dir = std::env::temp_dir().join(format!("impact_map_atomic_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("out.csv");
    write_atomic(&path, b"first").unwrap();
    write_atomic(&path, b"second").unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "second");
    let entries: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(entries.len(), 1, "only the target file remains");
    assert!(write_atomic(&dir.join("missing_dir/out.csv"), b"x").is_err());
    // never over a directory (issue 14: only a regular file or a new path)
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    assert!(write_atomic(&dir.join("sub"), b"x").is_err());
    assert!(dir.join("sub").is_dir());
    std::fs::remove_dir_all(dir.join("sub")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn parse_list_names_the_bad_item() {
    assert_eq!(parse_list("0, -1.5,2e-3").unwrap(), vec![0.0, -1.5, 2e-3]);
    assert!(
        parse_list("1,x,3")
            .unwrap_err()
            .to_string()
            .contains("item 2")
    );
    assert!(
        parse_list("1,inf")
            .unwrap_err()
            .to_string()
            .contains("not finite")
    );
}

/// The screenshot writer: a PNG that decodes to the same pixels; a buffer of the wrong length is an error.
#[test]
fn write_png_rgb_round_trips_and_checks_the_buffer() {
    let dir = std::env::temp_dir().join(format!("impact_map_png_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shot.png");
    let (w, h) = (5u32, 3u32);
    let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 17 % 256) as u8).collect();
    write_png_rgb(&path, w, h, rgb.clone()).unwrap();
    let back = image::open(&path).unwrap().to_rgb8();
    assert_eq!((back.width(), back.height()), (w, h));
    assert_eq!(back.into_raw(), rgb);
    let e = write_png_rgb(&dir.join("bad.png"), w, h, vec![0; 7]).unwrap_err();
    assert!(e.to_string().contains("5x3"), "{e}");
    assert!(!dir.join("bad.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Messages print numbers readably: `1e308` as `1e308`, not 309 digits (issue 14's hostile corpus).
#[test]
fn messages_print_huge_numbers_in_scientific_notation() {
    use impact_map::util::Num;
    assert_eq!(Num(1e308).to_string(), "1e308");
    assert_eq!(Num(-2.5e-9).to_string(), "-2.5e-9");
    assert_eq!(Num(0.3).to_string(), "0.3");
    assert_eq!(Num(3.2e9).to_string(), "3200000000");
    assert_eq!(Num(f64::NAN).to_string(), "NaN");
    let law = impact_map::contact::HuntCrossley {
        stiffness: 1e308,
        ..Default::default()
    };
    assert!(
        law.validate()
            .unwrap_err()
            .to_string()
            .contains("= 1e308 must")
    );
}
