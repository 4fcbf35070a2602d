//! README's plugin snippets are compiled examples: `plugin/examples/embed_plugin.rs` and
//! `plugin/examples/bodies_and_commands.rs`, which `cargo test` compiles.

#[test]
fn readme_embedding_snippet_is_the_compiled_example() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let example = std::fs::read_to_string(root.join("plugin/examples/embed_plugin.rs")).unwrap();
    let block = format!("```rust\n{}\n```", example.trim_end());
    assert!(
        readme.contains(&block),
        "README.md must contain plugin/examples/embed_plugin.rs verbatim in a ```rust block"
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
