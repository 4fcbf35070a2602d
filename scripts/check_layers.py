#!/usr/bin/env python3
"""Check the one-way layer rule of the core crate's src/ (standard library only).

Usage (from anywhere):
    python3 scripts/check_layers.py [SRC_DIR]     # default: src/ of the repository holding this script
    python3 scripts/check_layers.py --self-test   # check the checker on a planted fake tree

A layer is a top-level module of src/: a file src/x.rs or a directory src/x/ (with its files). A file of
layer X may name layer Y only if Y is X or Y is in ALLOWED[X]. src/lib.rs, src/main.rs and src/bin/ are
exempt. A reference is any path reaching the crate root:
    use crate::foo::...;            crate::foo::bar(...) anywhere in code (types, expressions, macros)
    use crate::{foo, bar::{baz}};   (nested braces over several lines: every item is checked)
    super::...::foo                 when the `super`s climb exactly to the crate root (file depth plus
                                    inline `mod name { ... }` blocks)
    crate::Name                     a name re-exported by lib.rs (`pub use model::{Model, ...}`) counts as
                                    a use of the module it comes from
    "crate::foo::bar"               a string literal that is exactly such a path (serde `with = "..."`)
Comments (//, ///, //!, /* */ nested) and other string, raw-string and char literals are ignored.
A module on disk that is not in ALLOWED, or a `crate::name` that is neither a module in ALLOWED nor an
item of lib.rs, is an error too: add new modules to the table.

Output: one line per violation, `src/path.rs:LINE: layer 'X' uses 'Y' (allowed: ...)`, and exit 1; or
`layers OK (N files)` and exit 0. Exit 2 on a bad table or a missing SRC_DIR.
"""
import os
import re
import sys
import tempfile

# module -> the modules it may use (besides itself). Bottom layers first.
ALLOWED = {
    # base: no project imports
    "util": set(),
    "convert": set(),
    "fit": set(),
    "spatial": {"util"},
    "model": {"spatial", "util"},
    "actuation": {"util"},
    "robot": {"model", "actuation", "util"},
    "dynamics": {"spatial", "model", "util"},
    "contact": {"dynamics", "robot", "model", "spatial", "convert", "util"},
    "predictor": {"contact", "dynamics", "robot", "actuation", "model", "spatial", "util"},
    "control": {"predictor", "contact", "dynamics", "robot", "actuation", "model", "spatial", "util"},
    "sim": {"control", "predictor", "contact", "dynamics", "robot", "actuation", "model", "spatial",
            "convert", "fit", "util"},
    "rapier": {"sim", "control", "predictor", "contact", "dynamics", "robot", "actuation", "model",
               "spatial", "convert", "fit", "util"},
    # embedded robot files and scenarios (loads through sim::Scenario)
    "assets": {"sim", "control", "predictor", "contact", "dynamics", "robot", "actuation", "model",
               "spatial", "convert", "fit", "util"},
    "analysis": {"assets", "rapier", "sim", "control", "predictor", "contact", "dynamics", "robot",
                 "actuation", "model", "spatial", "convert", "fit", "util"},
    "campaign": {"analysis", "assets", "rapier", "sim", "control", "predictor", "contact", "dynamics",
                 "robot", "actuation", "model", "spatial", "convert", "fit", "util"},
}

# files and directories of src/ that are not layers
EXEMPT = {"lib.rs", "main.rs", "bin"}

IDENT = re.compile(r"(?:r#)?[A-Za-z_][A-Za-z0-9_]*")
CRATE_PATH = re.compile(r"(?<![\w$])\$?crate\s*::\s*")
SUPER_CHAIN = re.compile(r"(?<!\w)(?:super\s*::\s*)+")
INLINE_MOD = re.compile(r"\bmod\s+(?:r#)?[A-Za-z_]\w*\s*\{")
PATH_STRING = re.compile(r"\s*crate\s*::\s*[A-Za-z_]\w*(?:\s*::\s*[A-Za-z_]\w*)*\s*")


def _is_ident_char(c):
    return c.isalnum() or c == "_"


def strip_rust(text):
    """(code, path_strings): `text` with comments and literals blanked (same length, newlines kept),
    and the (offset, content) of the string literals whose whole content is a `crate::` path."""
    out = list(text)
    path_strings = []
    n = len(text)

    def blank(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    i = 0
    raw_start = re.compile(r"[bc]?r(#*)\"")
    while i < n:
        c = text[i]
        nxt = text[i + 1] if i + 1 < n else ""
        if c == "/" and nxt == "/":
            j = text.find("\n", i)
            j = n if j < 0 else j
            blank(i, j)
            i = j
        elif c == "/" and nxt == "*":
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            blank(i, j)
            i = j
        elif c in "bcr" and (i == 0 or not _is_ident_char(text[i - 1])) and raw_start.match(text, i):
            m = raw_start.match(text, i)
            close = '"' + m.group(1)
            j = text.find(close, m.end())
            j = n if j < 0 else j + len(close)
            body = text[m.end():max(m.end(), j - len(close))]
            if PATH_STRING.fullmatch(body):
                path_strings.append((m.end(), body))
            blank(i, j)
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            body = text[i + 1:min(j, n)]
            if PATH_STRING.fullmatch(body):
                path_strings.append((i + 1, body))
            j = min(j + 1, n)
            blank(i, j)
            i = j
        elif c == "'":
            if nxt == "\\":  # '\n', '\'', '\u{..}'
                j = text.find("'", i + 3)
                j = n if j < 0 else j + 1
                blank(i, j)
                i = j
            elif i + 2 < n and text[i + 2] == "'" and nxt != "\n":  # 'x', '"'
                blank(i, i + 3)
                i += 3
            else:  # a lifetime or a label
                i += 1
        else:
            i += 1
    return "".join(out), path_strings


def parse_root_items(s, i):
    """The first segments named at s[i] (just after `crate::`): [(name or '*', offset)]; a `{...}`
    group (nested, several lines) gives one entry per item."""
    n = len(s)
    while i < n and s[i].isspace():
        i += 1
    if i >= n:
        return [], i
    if s[i] == "{":
        return _parse_group(s, i)
    if s[i] == "*":
        return [("*", i)], i + 1
    m = IDENT.match(s, i)
    if m:
        return [(m.group(0).removeprefix("r#"), i)], m.end()
    return [], i


def _parse_group(s, i):
    items, j, n = [], i + 1, len(s)
    while j < n:
        while j < n and (s[j].isspace() or s[j] == ","):
            j += 1
        if j >= n:
            break
        if s[j] == "}":
            return items, j + 1
        sub, j = parse_root_items(s, j)
        items += sub
        # skip the rest of this item (`::{...}`, ` as x`) up to its ',' or the group's '}'
        depth = 0
        while j < n:
            if s[j] == "{":
                depth += 1
            elif s[j] == "}":
                if depth == 0:
                    break
                depth -= 1
            elif s[j] == "," and depth == 0:
                break
            j += 1
    return items, j


def inline_mod_depths(code):
    """Sorted [(offset, depth)]: the number of inline `mod x { }` blocks open from offset on."""
    opens = {m.end() - 1 for m in INLINE_MOD.finditer(code)}
    stack, depth, changes = [], 0, [(0, 0)]
    for k, c in enumerate(code):
        if c == "{":
            is_mod = k in opens
            stack.append(is_mod)
            if is_mod:
                depth += 1
                changes.append((k, depth))
        elif c == "}" and stack:
            if stack.pop():
                depth -= 1
                changes.append((k, depth))
    return changes


def depth_at(changes, pos):
    d = 0
    for off, dep in changes:
        if off > pos:
            break
        d = dep
    return d


def parse_lib(lib_text):
    """From lib.rs: declared modules, re-exported names -> source module (None: not a crate module),
    items defined at the root, and the `extern crate self as NAME` alias if any."""
    code, _ = strip_rust(lib_text)
    mods = set(re.findall(r"\bmod\s+(?:r#)?([A-Za-z_]\w*)\s*;", code))
    items = set(re.findall(
        r"\b(?:fn|struct|enum|union|trait|type|const|static|macro_rules!)\s+(?:r#)?([A-Za-z_]\w*)", code))
    items |= set(re.findall(r"\bmod\s+(?:r#)?([A-Za-z_]\w*)\s*\{", code))
    alias = re.search(r"\bextern\s+crate\s+self\s+as\s+([A-Za-z_]\w*)\s*;", code)
    reexports = {}
    for m in re.finditer(r"\buse\s+([^;]*);", code):
        for name, src in _use_leaves(m.group(1)):
            reexports[name] = src
    return mods, reexports, items, alias.group(1) if alias else None


def _use_leaves(tree, prefix=()):
    """(bound name, first crate-relative segment) for each leaf of a use tree."""
    out, depth, start, parts = [], 0, 0, []
    tree = tree.strip()
    # split on top-level commas only when called on a group's contents
    for k, c in enumerate(tree + ","):
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(tree[start:k])
            start = k + 1
    for part in parts:
        part = part.strip()
        if not part:
            continue
        brace = part.find("{")
        if brace >= 0:
            head = [p.strip() for p in part[:brace].split("::") if p.strip()]
            out += _use_leaves(part[brace + 1:part.rfind("}")], prefix + tuple(head))
            continue
        alias = None
        if re.search(r"\sas\s", part):
            part, alias = [x.strip() for x in re.split(r"\sas\s", part, maxsplit=1)]
        segs = list(prefix) + [p.strip() for p in part.split("::") if p.strip()]
        while segs and segs[0] in ("crate", "self", "$crate"):
            segs = segs[1:]
        if not segs or segs[-1] == "*" or segs[0] == "super":
            continue
        name = alias or (segs[-2] if segs[-1] == "self" and len(segs) > 1 else segs[-1])
        out.append((name, segs[0]))
    return out


def file_depth(rel_parts):
    return len(rel_parts) - (1 if rel_parts[-1] == "mod.rs" else 0)


def collect_files(src):
    """{module: [relative paths of its .rs files]} for the non-exempt entries of src/."""
    layers = {}
    for entry in sorted(os.listdir(src)):
        if entry.startswith(".") or entry in EXEMPT:
            continue
        full = os.path.join(src, entry)
        if os.path.isdir(full):
            files = []
            for root, dirs, names in os.walk(full):
                dirs[:] = sorted(d for d in dirs if not d.startswith("."))
                files += [os.path.relpath(os.path.join(root, f), src) for f in sorted(names)
                          if f.endswith(".rs")]
            files.sort(key=lambda r: r != os.path.join(entry, "mod.rs"))  # mod.rs first
            if files:
                layers.setdefault(entry, []).extend(files)
        elif entry.endswith(".rs"):
            layers.setdefault(entry[:-3], []).insert(0, entry)
    return layers


def check_table(table):
    errors = []
    for k, deps in table.items():
        for d in sorted(deps):
            if d not in table:
                errors.append(f"ALLOWED['{k}'] names '{d}', which is not a key of ALLOWED")
            if d == k:
                errors.append(f"ALLOWED['{k}'] names itself")
    state = {}

    def visit(k, path):
        if state.get(k) == 1:
            errors.append("ALLOWED has a cycle: " + " -> ".join(path + [k]))
            return
        if state.get(k) == 2:
            return
        state[k] = 1
        for d in sorted(table.get(k, ())):
            if d in table and d != k:
                visit(d, path + [k])
        state[k] = 2

    for k in table:
        visit(k, [])
    return errors


def check(src, table=ALLOWED, label=None):
    """(violations, number of files checked); a violation is (path, line, kind, layer, used, text)."""
    label = label if label is not None else os.path.basename(os.path.normpath(src))
    lib_path = os.path.join(src, "lib.rs")
    lib_text = open(lib_path, encoding="utf-8").read() if os.path.exists(lib_path) else ""
    lib_mods, reexports, root_items, self_alias = parse_lib(lib_text)
    layers = collect_files(src)
    disk_mods = set(layers)
    violations, nfiles = [], 0

    def allowed_text(x):
        return ", ".join(sorted(table[x])) or "none"

    for layer, files in layers.items():
        if layer not in table:
            first = files[0]
            violations.append((os.path.join(label, first), 1, "unlisted", layer, layer,
                               f"layer '{layer}' is not in ALLOWED (add it to the table in "
                               f"scripts/check_layers.py)"))
            nfiles += len(files)
            continue
        for rel in files:
            nfiles += 1
            text = open(os.path.join(src, rel), encoding="utf-8").read()
            code, path_strings = strip_rust(text)
            line_starts = [0] + [k + 1 for k, c in enumerate(code) if c == "\n"]

            def line_of(pos):
                lo, hi = 0, len(line_starts)
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if line_starts[mid] <= pos:
                        lo = mid
                    else:
                        hi = mid
                return lo + 1

            refs = []  # (name or '*', offset)
            for m in CRATE_PATH.finditer(code):
                refs += parse_root_items(code, m.end())[0]
            if self_alias:
                for m in re.finditer(r"(?<![\w:])" + re.escape(self_alias) + r"\s*::\s*", code):
                    refs += parse_root_items(code, m.end())[0]
            for off, body in path_strings:
                m = CRATE_PATH.search(body)
                if m:
                    refs += [(name, off) for name, _ in parse_root_items(body, m.end())[0]]
            depth = file_depth(rel.split(os.sep))
            mod_changes = inline_mod_depths(code)
            for m in SUPER_CHAIN.finditer(code):
                k = m.group(0).count("super")
                if k == depth + depth_at(mod_changes, m.start()):
                    refs += parse_root_items(code, m.end())[0]

            seen = set()
            for name, off in refs:
                line = line_of(off)
                if name in ("self", "super"):
                    continue
                if name == "*":
                    kind, used, msg = "glob", "*", (f"layer '{layer}' uses '*' (a glob of the crate root; "
                                                    f"name the modules; allowed: {allowed_text(layer)})")
                else:
                    target = name
                    if name not in table and name in reexports:
                        target = reexports[name]
                    if target in table:
                        if target == layer or target in table[layer]:
                            continue
                        kind, used = "upward", target
                        via = "" if target == name else f" via crate::{name}"
                        msg = f"layer '{layer}' uses '{target}'{via} (allowed: {allowed_text(layer)})"
                    elif target in lib_mods or target in disk_mods:
                        kind, used = "unlisted", target
                        msg = (f"layer '{layer}' uses '{target}', which is not in ALLOWED (add it to the "
                               f"table in scripts/check_layers.py)")
                    elif name in reexports or name in root_items:
                        continue  # an external re-export, or an item of the (exempt) crate root
                    else:
                        kind, used = "unknown", name
                        msg = (f"layer '{layer}' uses unknown 'crate::{name}' (not a module in ALLOWED "
                               f"nor an item of lib.rs)")
                key = (line, kind, used)
                if key in seen:
                    continue
                seen.add(key)
                violations.append((os.path.join(label, rel), line, kind, layer, used, msg))
    violations.sort(key=lambda v: (v[0], v[1], v[4]))
    return violations, nfiles


# ---------------------------------------------------------------------------------------------------------
# self-test: a fake tree; lines that must be flagged end in `// EXPECT kind:used` (a comment, so the
# checker itself never sees the marker).

FAKE_TREE = {
    "lib.rs": """\
//! fake crate root (exempt)
pub mod util;
pub mod convert;
pub mod spatial;
pub mod model;
pub mod dynamics;
pub mod contact;
pub mod sim;
pub mod extra;
pub use model::{Model, mesh::Mesh as RootMesh};
pub use sim::Simulator;
pub use nalgebra;
pub fn root_helper() {}
""",
    "util.rs": """\
//! util: the bottom layer; nothing here may be flagged
// use crate::sim::Simulator;        a line comment
/// doc: [`crate::sim::Simulator`]
/* block /* nested crate::sim::X */ still comment crate::dynamics::Y */
pub const S: &str = "crate::sim::X is only text here";
pub const R: &str = r#"use crate::dynamics::Data; "quoted" "#;
pub const C: char = '"';
pub fn f<'a>(x: &'a str) -> &'a str { let _q = '\\''; x }
pub fn g() { crate::util::f("x"); crate::root_helper(); let _ = crate::nalgebra::zero::<f64>; }
""",
    "convert.rs": "pub struct Z;\n",
    "spatial.rs": "use crate::util::f;\npub struct X;\npub fn make() -> X { X }\n",
    "model/mod.rs": """\
//! model: may use spatial and util
use crate::dynamics::Data; // EXPECT upward:dynamics
use crate::spatial::X;
use super::util;
pub mod inner;
pub mod mesh;
pub struct Model;
""",
    "model/inner.rs": """\
use super::Model;
pub fn g() -> crate::util::T { crate::spatial::make() }
pub fn h() -> super::super::sim::Simulator { todo!() } // EXPECT upward:sim
pub fn k(s: &str) -> usize { s.len() + crate::dynamics::N } // EXPECT upward:dynamics
""",
    "model/mesh.rs": "pub struct Mesh;\n",
    "contact/mod.rs": """\
use crate::{
    spatial::X,
    sim::Y, // EXPECT upward:sim
};
use crate::{util::{a, b::{c, d}}, convert::Z as Zed};
use crate::{
    convert::{
        self,
        Z,
    },
    model::Model, // EXPECT upward:model
};
pub fn f(x: crate::Model) {} // EXPECT upward:model
pub fn g() { let _ = crate::RootMesh; } // EXPECT upward:model
""",
    "dynamics/mod.rs": """\
pub struct Data;
pub const N: usize = 1;
pub fn make() { let _ = crate::model::Model; let _m: crate::Model = todo!(); }
pub fn quoted() -> char { let c = '"'; let _ = crate::contact::f; c } // EXPECT upward:contact
#[derive(serde::Deserialize)]
pub struct Cfg { #[serde(default = "crate::sim::defaults")] a: f64 } // EXPECT upward:sim
#[cfg(test)]
mod tests {
    use super::*;
    use super::super::sim::Simulator; // EXPECT upward:sim
    mod deeper {
        use super::super::super::{util, contact}; // EXPECT upward:contact
    }
}
""",
    "sim/mod.rs": """\
use crate::{model, dynamics::Data, contact};
use crate::sim::inner::Thing;
pub struct Simulator;
pub struct Y;
pub fn defaults() -> f64 { 0.0 }
pub fn bad() { crate::nowhere::call(); } // EXPECT unknown:nowhere
pub fn worse() { let _ = crate::extra::E; } // EXPECT unlisted:extra
""",
    "sim/inner.rs": "pub struct Thing;\nuse crate::*; // EXPECT glob:*\n",
    "extra.rs": "pub struct E; // EXPECT unlisted:extra\n",
    "bin/tool/main.rs": "use crate::anything::Goes;\nfn main() {}\n",
}


def _write_tree(root, tree):
    for rel, text in tree.items():
        path = os.path.join(root, *rel.split("/"))
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)


def _expected(tree):
    exp = set()
    for rel, text in tree.items():
        for k, line in enumerate(text.splitlines(), 1):
            m = re.search(r"// EXPECT (\w+):(\S+)", line)
            if m:
                exp.add((os.path.join("src", *rel.split("/")), k, m.group(1), m.group(2)))
    return exp


# The fake tree plants `contact -> model` and `contact -> dynamics` as upward imports: the self-test
# runs against the real table with `contact` restricted to its geometry-only neighbours.
SELF_TEST_TABLE = dict(ALLOWED, contact={"convert", "spatial", "util"})


def self_test():
    ok = True
    with tempfile.TemporaryDirectory(prefix="check_layers_") as tmp:
        src = os.path.join(tmp, "src")
        _write_tree(src, FAKE_TREE)
        violations, nfiles = check(src, table=SELF_TEST_TABLE)
        got = {(v[0], v[1], v[2], v[4]) for v in violations}
        want = _expected(FAKE_TREE)
        for miss in sorted(want - got):
            print(f"self-test: NOT flagged: {miss[0]}:{miss[1]} ({miss[2]} '{miss[3]}')")
            ok = False
        for extra in sorted(got - want):
            print(f"self-test: wrongly flagged: {extra[0]}:{extra[1]} ({extra[2]} '{extra[3]}')")
            ok = False
        if nfiles != len([r for r in FAKE_TREE if r != "lib.rs" and not r.startswith("bin/")]):
            print(f"self-test: counted {nfiles} files")
            ok = False

        # the same tree without the planted lines (and without the unlisted module) must pass
        clean = {rel: "".join(l for l in text.splitlines(True) if "// EXPECT" not in l)
                 for rel, text in FAKE_TREE.items() if rel != "extra.rs"}
        clean["lib.rs"] = clean["lib.rs"].replace("pub mod extra;\n", "")
        src2 = os.path.join(tmp, "clean", "src")
        _write_tree(src2, clean)
        violations2, _ = check(src2, table=SELF_TEST_TABLE)
        for v in violations2:
            print(f"self-test: clean tree flagged: {v[0]}:{v[1]}: {v[5]}")
            ok = False

    table_errors = check_table({"a": {"b"}, "b": {"a"}, "c": {"zz"}})
    if not any("cycle" in e for e in table_errors) or not any("'zz'" in e for e in table_errors):
        print(f"self-test: table check missed a cycle or an unknown name: {table_errors}")
        ok = False
    if check_table(ALLOWED):
        print("self-test: ALLOWED itself is inconsistent")
        ok = False
    print(f"self-test {'OK' if ok else 'FAILED'} ({len(want)} planted violations)")
    return 0 if ok else 1


def main(argv):
    args = argv[1:]
    if args and args[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0
    if args == ["--self-test"]:
        return self_test()
    if len(args) > 1 or (args and args[0].startswith("-")):
        print("usage: check_layers.py [SRC_DIR] | --self-test", file=sys.stderr)
        return 2
    table_errors = check_table(ALLOWED)
    if table_errors:
        for e in table_errors:
            print(f"check_layers.py: {e}", file=sys.stderr)
        return 2
    if args:
        src = args[0]
        label = os.path.normpath(src)
    else:
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        src = os.path.join(root, "src")
        label = "src"
    if not os.path.isdir(src):
        print(f"check_layers.py: no directory {src}", file=sys.stderr)
        return 2
    violations, nfiles = check(src, label=label)
    for path, line, _kind, _layer, _used, msg in violations:
        print(f"{path}:{line}: {msg}")
    if violations:
        return 1
    print(f"layers OK ({nfiles} files)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
