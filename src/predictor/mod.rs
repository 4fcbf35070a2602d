//! The refined impact map, eqs (9)–(16).
