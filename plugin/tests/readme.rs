//! The docs' plugin snippets are compiled examples, which `cargo test` compiles:
//! `plugin/examples/embed_plugin.rs` in the book's Bevy chapter, `plugin/examples/bodies_and_commands.rs`
//! in README.

#[test]
fn readme_embedding_snippet_is_the_compiled_example() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let book = std::fs::read_to_string(root.join("docs/book/src/bevy-plugin.md")).unwrap();
    let example = std::fs::read_to_string(root.join("plugin/examples/embed_plugin.rs")).unwrap();
    let block = format!("```rust\n{}\n```", example.trim_end());
    assert!(
        book.contains(&block),
        "docs/book/src/bevy-plugin.md must contain plugin/examples/embed_plugin.rs verbatim in a ```rust block"
    );
    let lines = example.lines().count();
    assert!(lines <= 22, "the snippet stays short ({lines} lines)");
}

#[test]
fn readme_bodies_snippet_is_the_compiled_example() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let example =
        std::fs::read_to_string(root.join("plugin/examples/bodies_and_commands.rs")).unwrap();
    let block = format!("```rust\n{}\n```", example.trim_end());
    assert!(
        readme.contains(&block),
        "README.md must contain plugin/examples/bodies_and_commands.rs verbatim in a ```rust block"
    );
    let lines = example.lines().count();
    assert!(lines <= 30, "the snippet stays short ({lines} lines)");
}
