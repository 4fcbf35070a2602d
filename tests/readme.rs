//! The book's Rapier embedding snippet is `examples/rapier_embed.rs`, which `cargo test` compiles, the
//! book's module table lists every top-level module of `src/`, and README's Python example is
//! `python/examples/quickstart.py`, which CI runs.

#[test]
fn readme_rapier_snippet_is_the_compiled_example() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let book = std::fs::read_to_string(root.join("docs/book/src/rapier.md")).unwrap();
    let example = std::fs::read_to_string(root.join("examples/rapier_embed.rs")).unwrap();
    let block = format!("```rust\n{}\n```", example.trim_end());
    assert!(
        book.contains(&block),
        "docs/book/src/rapier.md must contain examples/rapier_embed.rs verbatim in a ```rust block"
    );
}

#[test]
fn readme_module_table_lists_every_module() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("docs/book/src/architecture.md")).unwrap();
    let lib = std::fs::read_to_string(root.join("src/lib.rs")).unwrap();
    let modules: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';'))
        .collect();
    assert!(modules.len() >= 15, "{modules:?}");
    let table: Vec<&str> = readme
        .lines()
        .skip_while(|l| !l.starts_with("| module | content | may use |"))
        .take_while(|l| l.starts_with('|'))
        .collect();
    for m in modules {
        assert!(
            table.iter().any(|row| row
                .split('|')
                .nth(1)
                .is_some_and(|c| c.contains(&format!("`{m}`")))),
            "the book's module table (architecture.md) has no row for `{m}`"
        );
    }
}

#[test]
fn readme_python_snippet_is_the_quickstart_ci_runs() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let example = std::fs::read_to_string(root.join("python/examples/quickstart.py")).unwrap();
    let block = format!("```python\n{}\n```", example.trim_end());
    assert!(
        readme.contains(&block),
        "README.md must contain python/examples/quickstart.py verbatim in a ```python block"
    );
    assert!(
        readme.contains("python3 -m venv .venv && .venv/bin/pip install ./python"),
        "README.md must show the install command CI uses"
    );
}

/// README stays the user's page: at most 200 lines, the long explanations in the book.
#[test]
fn readme_is_at_most_200_lines() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let n = std::fs::read_to_string(root.join("README.md"))
        .unwrap()
        .lines()
        .count();
    assert!(n <= 200, "README.md has {n} lines");
}
