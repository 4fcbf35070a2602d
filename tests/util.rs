//! Atomic writes and list parsing used by the CLI.

use impact_map::util::{parse_list, write_atomic};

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
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn parse_list_names_the_bad_item() {
    assert_eq!(parse_list("0, -1.5,2e-3").unwrap(), vec![0.0, -1.5, 2e-3]);
    assert!(parse_list("1,x,3").unwrap_err().contains("item 2"));
    assert!(parse_list("1,inf").unwrap_err().contains("not finite"));
}
