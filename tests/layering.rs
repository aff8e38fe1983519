//! The layering rule of the crate, checked from its source text.
//!
//! The library is a stack of layers, one top-level module each, ranked in [`RANKS`]. A file may
//! name only its own layer and the layers below it, so that dependencies run one way and a
//! reader can tell from a file's folder what it may touch. The binary (`src/main.rs` and
//! `src/cli/`) sits on top; it is not part of the library, which must never name it.
//!
//! The scanner is small and hand-written (no parser crate): it skips comments and literals,
//! reads `use` trees and inline paths that start with `crate`, `$crate`, `super`, `self`, a child
//! module or a module brought in by a `use`, and resolves each to the deepest module file it
//! reaches. It does not expand macros: a path built inside a macro invocation is read as written.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::Path;

/// The library's layers: a file of rank r may name ranks ≤ r. Add a new top-level module here.
const RANKS: &[(&str, u32)] = &[
    ("numerics", 0),
    ("error", 1),
    ("model", 2),
    ("engine", 3),
    ("problem", 4),
    ("identify", 5),
    ("query", 6),
    ("report", 7),
    ("commands", 8),
    ("io", 9),
    ("serve", 10),
];

/// The binary's module tree below `src/main.rs`; it is not in the library.
const BINARY_MODULE: &str = "cli";

fn rank(module: &str) -> Option<u32> {
    RANKS.iter().find(|(name, _)| *name == module).map(|&(_, r)| r)
}

// ---------------------------------------------------------------------------------------------
// Tokens: identifiers, `::` and single punctuation; comments and literals leave no trace but a
// placeholder token, so that a path is never glued across them.

#[derive(Debug, Clone)]
struct Token {
    text: String,
    line: usize,
}

const LITERAL: &str = "\"";

fn is_ident_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

fn is_ident_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

fn is_ident(text: &str) -> bool {
    text.chars().next().is_some_and(is_ident_start)
}

/// Skips a quoted string body from just after its opening `"`; returns the index after the close.
fn skip_string(c: &[char], mut i: usize, line: &mut usize) -> usize {
    while i < c.len() {
        match c[i] {
            '\\' => {
                if c.get(i + 1) == Some(&'\n') {
                    *line += 1;
                }
                i += 2;
            }
            '"' => return i + 1,
            ch => {
                if ch == '\n' {
                    *line += 1;
                }
                i += 1;
            }
        }
    }
    i
}

/// Skips a raw string body (no escapes) from just after its opening `"`, closed by `"` and
/// `hashes` times `#`.
fn skip_raw_string(c: &[char], mut i: usize, hashes: usize, line: &mut usize) -> usize {
    while i < c.len() {
        if c[i] == '"' && (1..=hashes).all(|k| c.get(i + k) == Some(&'#')) {
            return i + 1 + hashes;
        }
        if c[i] == '\n' {
            *line += 1;
        }
        i += 1;
    }
    i
}

/// Skips a char (or byte) literal from its opening `'`, or a lifetime's quote alone; returns
/// the next index and whether it was a literal.
fn skip_quote(c: &[char], i: usize) -> (usize, bool) {
    if c.get(i + 1) == Some(&'\\') {
        // The escaped character itself may be a quote: start looking for the close after it.
        let mut j = i + 3;
        while j < c.len() && c[j] != '\'' {
            j += 1;
        }
        (j + 1, true)
    } else if c.get(i + 2) == Some(&'\'') {
        (i + 3, true)
    } else {
        (i + 1, false) // a lifetime or label: its name follows as an identifier
    }
}

fn tokens(src: &str) -> Vec<Token> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut line = 1;
    let mut i = 0;
    let mut push = |text: &str, line: usize| {
        out.push(Token {
            text: text.to_string(),
            line,
        })
    };
    while i < c.len() {
        let ch = c[i];
        let at = line;
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && c.get(i + 1) == Some(&'*') {
            // Block comments nest.
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if c[i] == '\n' {
                        line += 1;
                    }
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_string(&c, i + 1, &mut line);
            push(LITERAL, at);
        } else if ch == '\'' {
            let (next, literal) = skip_quote(&c, i);
            i = next;
            if literal {
                push(LITERAL, at);
            }
        } else if ch.is_ascii_digit() {
            while i < c.len() && (is_ident_char(c[i]) || c[i] == '.' && c.get(i + 1).is_some_and(char::is_ascii_digit))
            {
                i += 1;
            }
            push("0", at);
        } else if is_ident_start(ch) {
            let start = i;
            while i < c.len() && is_ident_char(c[i]) {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let next = c.get(i).copied();
            match (word.as_str(), next) {
                ("r" | "br" | "cr", Some('#' | '"')) => {
                    let mut hashes = 0;
                    while c.get(i + hashes) == Some(&'#') {
                        hashes += 1;
                    }
                    if c.get(i + hashes) == Some(&'"') {
                        i = skip_raw_string(&c, i + hashes + 1, hashes, &mut line);
                        push(LITERAL, at);
                    } else if word == "r" && hashes == 1 && c.get(i + 1).is_some_and(|&x| is_ident_start(x)) {
                        // A raw identifier `r#name`: the name is the token.
                        let start = i + 1;
                        i = start;
                        while i < c.len() && is_ident_char(c[i]) {
                            i += 1;
                        }
                        push(&c[start..i].iter().collect::<String>(), at);
                    } else {
                        push(&word, at);
                    }
                }
                ("b" | "c", Some('"')) => {
                    i = skip_string(&c, i + 1, &mut line);
                    push(LITERAL, at);
                }
                ("b", Some('\'')) => {
                    i = skip_quote(&c, i).0;
                    push(LITERAL, at);
                }
                _ => push(&word, at),
            }
        } else if ch == ':' && c.get(i + 1) == Some(&':') {
            push("::", at);
            i += 2;
        } else if ch == '$' {
            // `$crate` inside a macro is this crate: read it as `crate`.
            i += 1;
        } else {
            push(&ch.to_string(), at);
            i += 1;
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Paths as written, each with the module (file module plus inline `mod x { }`) it is written in.

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    /// A leaf of a `use` tree; `bind` is the name it brings in (none for a glob or `as _`).
    Use { bind: Option<String> },
    /// A path in code (types, calls, `impl`, `pub(in …)`).
    Inline,
    /// A `mod name;` declaration.
    Decl,
}

#[derive(Debug, Clone)]
struct Written {
    segments: Vec<String>,
    line: usize,
    scope: Vec<String>,
    kind: Kind,
}

fn text(t: &[Token], i: usize) -> &str {
    t.get(i).map_or("", |tok| tok.text.as_str())
}

/// Reads one use tree at `i` below `prefix`; returns the index after it.
fn use_tree(t: &[Token], mut i: usize, prefix: &[String], scope: &[String], out: &mut Vec<Written>) -> usize {
    let mut segments = prefix.to_vec();
    let mut line = t.get(i).map_or(0, |tok| tok.line);
    loop {
        match text(t, i) {
            "{" => {
                i += 1;
                while i < t.len() && text(t, i) != "}" {
                    let next = use_tree(t, i, &segments, scope, out);
                    i = if next == i { i + 1 } else { next };
                    if text(t, i) == "," {
                        i += 1;
                    }
                }
                return i + 1;
            }
            "*" => {
                out.push(Written {
                    segments,
                    line,
                    scope: scope.to_vec(),
                    kind: Kind::Use { bind: None },
                });
                return i + 1;
            }
            "::" if segments.is_empty() => return i + 1, // `use ::name`: an external crate
            word if is_ident(word) => {
                line = t[i].line;
                // `self` after a prefix (`a::{self, b}`) names the prefix itself.
                let braced_self = word == "self" && !segments.is_empty();
                if !braced_self {
                    segments.push(word.to_string());
                }
                i += 1;
                if text(t, i) == "::" && !braced_self {
                    i += 1;
                    continue;
                }
                let bind = if text(t, i) == "as" {
                    i += 2;
                    Some(text(t, i - 1).to_string()).filter(|b| b != "_")
                } else {
                    segments.last().cloned()
                };
                out.push(Written {
                    segments,
                    line,
                    scope: scope.to_vec(),
                    kind: Kind::Use { bind },
                });
                return i;
            }
            _ => return i + 1,
        }
    }
}

/// Every path a source text writes, with `module` the module path of its file.
fn written_paths(src: &str, module: &[String]) -> Vec<Written> {
    let t = tokens(src);
    let mut out = Vec::new();
    // Inline modules open at a brace depth; the scope is the file's module plus their names.
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let scope_of = |inline: &[(String, usize)]| {
        let mut s = module.to_vec();
        s.extend(inline.iter().map(|(name, _)| name.clone()));
        s
    };
    let mut i = 0;
    while i < t.len() {
        let word = text(&t, i);
        match word {
            "{" => depth += 1,
            "}" => {
                depth = depth.saturating_sub(1);
                while inline.last().is_some_and(|&(_, d)| d > depth) {
                    inline.pop();
                }
            }
            "mod" if is_ident(text(&t, i + 1)) => {
                let name = text(&t, i + 1).to_string();
                match text(&t, i + 2) {
                    "{" => {
                        depth += 1;
                        inline.push((name, depth));
                        i += 3;
                        continue;
                    }
                    ";" => {
                        out.push(Written {
                            segments: vec![name],
                            line: t[i + 1].line,
                            scope: scope_of(&inline),
                            kind: Kind::Decl,
                        });
                        i += 3;
                        continue;
                    }
                    _ => {}
                }
            }
            "use" => {
                let scope = scope_of(&inline);
                i = use_tree(&t, i + 1, &[], &scope, &mut out);
                while i < t.len() && text(&t, i) != ";" {
                    i += 1;
                }
                continue;
            }
            _ if is_ident(word)
                && (i == 0 || text(&t, i - 1) != "::")
                && text(&t, i + 1) == "::"
                && is_ident(text(&t, i + 2)) =>
            {
                let line = t[i].line;
                let mut segments = vec![word.to_string()];
                i += 1;
                while text(&t, i) == "::" && is_ident(text(&t, i + 1)) {
                    segments.push(text(&t, i + 1).to_string());
                    i += 2;
                }
                out.push(Written {
                    segments,
                    line,
                    scope: scope_of(&inline),
                    kind: Kind::Inline,
                });
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

// ---------------------------------------------------------------------------------------------
// A crate: its files by module path, and each path resolved to the module file it names.

struct SourceFile {
    /// Path relative to the package, e.g. `src/query/sweep.rs`.
    rel: String,
    module: Vec<String>,
    text: String,
}

struct Crate {
    files: Vec<SourceFile>,
    by_module: BTreeMap<Vec<String>, usize>,
}

/// A path a file names, resolved.
#[derive(Debug, Clone)]
struct Named {
    line: usize,
    written: String,
    /// The absolute path below the crate root.
    absolute: Vec<String>,
    /// The module path of the deepest module file the path passes through.
    file_module: Vec<String>,
    kind: Kind,
}

impl Crate {
    fn new(files: Vec<SourceFile>) -> Crate {
        let by_module = files.iter().enumerate().map(|(k, f)| (f.module.clone(), k)).collect();
        Crate { files, by_module }
    }

    fn is_module(&self, path: &[String]) -> bool {
        self.by_module.contains_key(path)
    }

    fn file(&self, module: &[String]) -> &SourceFile {
        &self.files[self.by_module[module]]
    }

    /// The longest prefix of `absolute` that is a module file; an item name stops the walk.
    fn deepest(&self, absolute: &[String]) -> Vec<String> {
        let mut k = 0;
        while k < absolute.len() && self.is_module(&absolute[..k + 1]) {
            k += 1;
        }
        absolute[..k].to_vec()
    }

    /// `written` as an absolute path, or `None` for a path outside the crate (std, a dependency,
    /// a local type's associated item).
    fn absolute(
        &self,
        w: &Written,
        file_module: &[String],
        aliases: &BTreeMap<String, Vec<String>>,
    ) -> Option<Vec<String>> {
        let segments = &w.segments;
        let first = segments[0].as_str();
        let (base, rest) = match first {
            "crate" => (Vec::new(), &segments[1..]),
            "super" | "self" => {
                let mut base = w.scope.clone();
                let mut k = 0;
                while k < segments.len() && matches!(segments[k].as_str(), "super" | "self") {
                    if segments[k] == "super" {
                        base.pop()?;
                    }
                    k += 1;
                }
                (base, &segments[k..])
            }
            _ => {
                // A child module of the scope or of an enclosing scope in this file (a test module's
                // `use super::*` brings its parent's names), else a module a `use` brought in.
                let mut child = (file_module.len()..=w.scope.len()).rev().map(|k| {
                    let mut p = w.scope[..k].to_vec();
                    p.push(first.to_string());
                    p
                });
                let found = child.find(|p| self.is_module(p));
                match found.or_else(|| aliases.get(first).cloned()) {
                    Some(base) => (base, &segments[1..]),
                    None => return None,
                }
            }
        };
        let mut absolute = base;
        absolute.extend(rest.iter().cloned());
        Some(absolute)
    }

    /// Every path `file` names inside this crate, and its `mod x;` declarations.
    fn names(&self, file: &SourceFile) -> Vec<Named> {
        let written = written_paths(&file.text, &file.module);
        // Module names brought in by `use`; a second round lets one `use` build on another.
        let mut aliases = BTreeMap::new();
        for _ in 0..2 {
            for w in &written {
                if let Kind::Use { bind: Some(bind) } = &w.kind {
                    if let Some(abs) = self.absolute(w, &file.module, &aliases) {
                        if self.is_module(&abs) {
                            aliases.insert(bind.clone(), abs);
                        }
                    }
                }
            }
        }
        written
            .iter()
            .filter_map(|w| {
                let absolute = if w.kind == Kind::Decl {
                    let mut p = w.scope.clone();
                    p.push(w.segments[0].clone());
                    p
                } else {
                    self.absolute(w, &file.module, &aliases)?
                };
                Some(Named {
                    line: w.line,
                    written: w.segments.join("::"),
                    file_module: self.deepest(&absolute),
                    absolute,
                    kind: w.kind.clone(),
                })
            })
            .collect()
    }
}

// ---------------------------------------------------------------------------------------------
// The checks, each returning its failures as messages.

/// Library files naming a higher layer, the binary's `cli`, or the crate root's items.
fn layer_violations(lib: &Crate) -> Vec<String> {
    let mut failures = Vec::new();
    for file in &lib.files {
        let own = file.module.first().map(String::as_str);
        for n in lib.names(file) {
            let at = format!("{}:{}: `{}`", file.rel, n.line, n.written);
            if n.absolute.first().map(String::as_str) == Some(BINARY_MODULE) {
                failures.push(format!(
                    "{at} names the binary's `{BINARY_MODULE}`: the library must not know its front end; \
                     declare `mod {BINARY_MODULE};` in src/main.rs and move what the library needs below it"
                ));
                continue;
            }
            if n.kind == Kind::Decl {
                continue;
            }
            let Some(own) = own else { continue }; // the crate root may name any library module
            let Some(target) = n.file_module.first() else {
                failures.push(format!(
                    "{at} names an item of the crate root, not of a layer: name it through the module \
                     that defines it (e.g. `crate::error::Error`)"
                ));
                continue;
            };
            // A module without a rank is reported by `every_file_is_in_a_ranked_module`.
            if let (Some(r_own), Some(r_target)) = (rank(own), rank(target)) {
                if r_target > r_own {
                    failures.push(format!(
                        "{at} names `{target}` (rank {r_target}) from `{own}` (rank {r_own}): a layer may name \
                         only its own rank and below; move the shared piece down or the caller up"
                    ));
                }
            }
        }
    }
    failures
}

/// The file graph "A names B" (edges to self and `mod x;` declarations left out): for each
/// edge, the line in A that first makes it.
fn file_graph(krate: &Crate) -> BTreeMap<String, BTreeMap<String, usize>> {
    let mut graph: BTreeMap<String, BTreeMap<String, usize>> = BTreeMap::new();
    for file in &krate.files {
        let edges = graph.entry(file.rel.clone()).or_default();
        for n in krate.names(file) {
            if n.kind == Kind::Decl || !krate.is_module(&n.file_module) {
                continue;
            }
            let target = &krate.file(&n.file_module).rel;
            if *target != file.rel {
                let line = edges.entry(target.clone()).or_insert(n.line);
                *line = (*line).min(n.line);
            }
        }
    }
    graph
}

/// One message per strongly connected set of files: its members and a shortest circle through
/// the first of them.
fn cycles(graph: &BTreeMap<String, BTreeMap<String, usize>>) -> Vec<String> {
    let nodes: Vec<&String> = graph.keys().collect();
    let index: BTreeMap<&String, usize> = nodes.iter().enumerate().map(|(k, n)| (*n, k)).collect();
    let succ: Vec<Vec<usize>> = nodes
        .iter()
        .map(|n| graph[*n].keys().filter_map(|m| index.get(m).copied()).collect())
        .collect();
    // An edge as "file:line → file", the line in the first file that names the second.
    let edge = |a: usize, b: usize| format!("{}:{} → {}", nodes[a], graph[nodes[a]][nodes[b]], nodes[b]);
    let mut messages = Vec::new();
    for component in strongly_connected(&succ) {
        if component.len() < 2 {
            continue;
        }
        let members: BTreeSet<usize> = component.iter().copied().collect();
        let start = *members.first().expect("a component has members");
        // Breadth-first inside the component from `start` back to it.
        let mut parent: BTreeMap<usize, usize> = BTreeMap::new();
        let mut queue = VecDeque::from([start]);
        let mut last = None;
        'search: while let Some(a) = queue.pop_front() {
            for &b in &succ[a] {
                if b == start {
                    last = Some(a);
                    break 'search;
                }
                if members.contains(&b) && !parent.contains_key(&b) && b != start {
                    parent.insert(b, a);
                    queue.push_back(b);
                }
            }
        }
        let mut circle = vec![last.expect("a component of two or more files has a circle through each")];
        while circle.last() != Some(&start) {
            circle.push(parent[circle.last().unwrap()]);
        }
        circle.reverse();
        circle.push(start);
        let steps: Vec<String> = circle.windows(2).map(|w| edge(w[0], w[1])).collect();
        let names: Vec<&str> = members.iter().map(|&k| nodes[k].as_str()).collect();
        // Every edge inside the set: cutting the circle means removing some of these.
        let mut inside = Vec::new();
        for &a in &members {
            inside.extend(succ[a].iter().filter(|b| members.contains(b)).map(|&b| edge(a, b)));
        }
        messages.push(format!(
            "{} files name each other in a circle: {}\n  one circle ({} steps; file:line that names the next):\n    {}\n  \
             all {} edges inside the set:\n    {}",
            members.len(),
            names.join(", "),
            steps.len(),
            steps.join("\n    "),
            inside.len(),
            inside.join("\n    ")
        ));
    }
    messages
}

/// Tarjan's strongly connected components, iteratively (no recursion depth to worry about).
fn strongly_connected(succ: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let n = succ.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut components = Vec::new();
    let mut next = 0;
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut work = vec![(root, 0usize)];
        while let Some(top) = work.last_mut() {
            let (v, child) = *top;
            if child == 0 && index[v] == usize::MAX {
                index[v] = next;
                low[v] = next;
                next += 1;
                stack.push(v);
                on_stack[v] = true;
            }
            if let Some(&w) = succ[v].get(child) {
                top.1 += 1;
                if index[w] == usize::MAX {
                    work.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            work.pop();
            if let Some(&(u, _)) = work.last() {
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                let mut component = Vec::new();
                loop {
                    let w = stack.pop().expect("v is on the stack");
                    on_stack[w] = false;
                    component.push(w);
                    if w == v {
                        break;
                    }
                }
                components.push(component);
            }
        }
    }
    components
}

/// Files and folders under src/ whose top-level module has no rank, and ranks for missing modules.
fn unranked(rs_files: &[String], top_folders: &[String]) -> Vec<String> {
    let mut failures = Vec::new();
    let mut seen = BTreeSet::new();
    for rel in rs_files {
        if let Some(top) = top_module(rel) {
            seen.insert(top.clone());
            if top != BINARY_MODULE && rank(&top).is_none() {
                failures.push(format!(
                    "{rel} is in module `{top}`, which has no rank: add (\"{top}\", r) to RANKS at the top of \
                     tests/layering.rs, r at or above every layer it names and below every layer that names it \
                     — or move the file into the layer it belongs to"
                ));
            }
        }
    }
    for folder in top_folders {
        if folder != BINARY_MODULE && rank(folder).is_none() && !seen.contains(folder) {
            failures.push(format!(
                "src/{folder}/ is a folder of no ranked module: add (\"{folder}\", r) to RANKS at the top of \
                 tests/layering.rs, or move its contents into a ranked layer"
            ));
        }
    }
    for (name, _) in RANKS {
        if !seen.contains(*name) {
            failures.push(format!(
                "RANKS lists `{name}`, but there is no src/{name}.rs or src/{name}/mod.rs: remove it from RANKS \
                 at the top of tests/layering.rs, or add the module"
            ));
        }
    }
    failures
}

/// Lines of `#[path = …]` attributes: this test maps a file to its module by its place under src/,
/// which such an attribute would silently break.
fn path_attributes(src: &str) -> Vec<usize> {
    let t = tokens(src);
    t.windows(4)
        .filter(|w| w.iter().map(|tok| tok.text.as_str()).eq(["#", "[", "path", "="]))
        .map(|w| w[0].line)
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Reading the package's own tree.

/// The top-level module a file under src/ belongs to; `None` for the two crate roots.
fn top_module(rel: &str) -> Option<String> {
    let rest = rel.strip_prefix("src/")?;
    if rest == "lib.rs" || rest == "main.rs" {
        return None;
    }
    let first = rest.split('/').next()?;
    Some(first.strip_suffix(".rs").unwrap_or(first).to_string())
}

/// The module path of a file under src/: `src/query/sweep/mod.rs` → `[query, sweep]`.
fn module_path(rel: &str) -> Vec<String> {
    let rest = rel.strip_prefix("src/").unwrap_or(rel);
    if rest == "lib.rs" || rest == "main.rs" {
        return Vec::new();
    }
    let mut parts: Vec<String> = rest.split('/').map(str::to_string).collect();
    let last = parts.pop().unwrap_or_default();
    if last != "mod.rs" {
        parts.push(last.strip_suffix(".rs").unwrap_or(&last).to_string());
    }
    parts
}

fn is_binary_file(rel: &str) -> bool {
    rel == "src/main.rs" || top_module(rel).as_deref() == Some(BINARY_MODULE)
}

struct Tree {
    rs_files: Vec<String>,
    top_folders: Vec<String>,
    library: Crate,
    binary: Crate,
}

fn collect(dir: &Path, rel: &str, files: &mut Vec<String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let child = format!("{rel}/{name}");
        if path.is_dir() {
            collect(&path, &child, files);
        } else if name.ends_with(".rs") {
            files.push(child);
        }
    }
}

fn read_tree() -> Tree {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut rs_files = Vec::new();
    collect(&root.join("src"), "src", &mut rs_files);
    let mut top_folders: Vec<String> = std::fs::read_dir(root.join("src"))
        .expect("src/ is readable")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.is_dir())
        .map(|p| p.file_name().unwrap().to_string_lossy().to_string())
        .collect();
    top_folders.sort();
    let load = |binary: bool| {
        let files = rs_files
            .iter()
            .filter(|rel| is_binary_file(rel) == binary)
            .map(|rel| SourceFile {
                rel: rel.clone(),
                module: module_path(rel),
                text: std::fs::read_to_string(root.join(rel)).unwrap_or_else(|e| panic!("cannot read {rel}: {e}")),
            })
            .collect();
        Crate::new(files)
    };
    Tree {
        library: load(false),
        binary: load(true),
        rs_files,
        top_folders,
    }
}

fn fail_with(what: &str, failures: &[String]) {
    assert!(
        failures.is_empty(),
        "{what} ({} found):\n{}\n",
        failures.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------------
// The rules on this package.

#[test]
fn library_files_name_only_their_own_layer_and_below() {
    let tree = read_tree();
    fail_with("paths that break the downward rule", &layer_violations(&tree.library));
}

#[test]
fn no_circle_among_library_files() {
    let tree = read_tree();
    fail_with(
        "import circles among library files",
        &cycles(&file_graph(&tree.library)),
    );
}

#[test]
fn no_circle_among_binary_files() {
    let tree = read_tree();
    fail_with(
        "import circles among the binary's files",
        &cycles(&file_graph(&tree.binary)),
    );
}

#[test]
fn every_file_is_in_a_ranked_module() {
    let tree = read_tree();
    let mut failures = unranked(&tree.rs_files, &tree.top_folders);
    for file in tree.library.files.iter().chain(&tree.binary.files) {
        for line in path_attributes(&file.text) {
            failures.push(format!(
                "{}:{line}: a #[path] attribute puts a module where its file's place does not say: move the file",
                file.rel
            ));
        }
    }
    fail_with("files outside the rank table", &failures);
}

// ---------------------------------------------------------------------------------------------
// The scanner and the checks on small inline snippets, so that the rules fail for the right reasons.

fn module(path: &str) -> Vec<String> {
    if path.is_empty() {
        Vec::new()
    } else {
        path.split("::").map(str::to_string).collect()
    }
}

/// A crate of the given `(file, text)` pairs.
fn snippet_crate(files: &[(&str, &str)]) -> Crate {
    Crate::new(
        files
            .iter()
            .map(|(rel, text)| SourceFile {
                rel: rel.to_string(),
                module: module_path(rel),
                text: text.to_string(),
            })
            .collect(),
    )
}

/// What the file `rel` of `krate` names: absolute paths joined by `::`.
fn absolute_names(krate: &Crate, rel: &str) -> Vec<String> {
    let file = krate
        .files
        .iter()
        .find(|f| f.rel == rel)
        .expect("a file of the snippet crate");
    krate
        .names(file)
        .into_iter()
        .filter(|n| n.kind != Kind::Decl)
        .map(|n| n.absolute.join("::"))
        .collect()
}

#[test]
fn scanner_reads_grouped_and_nested_use_trees() {
    let krate = snippet_crate(&[
        ("src/lib.rs", ""),
        ("src/engine/mod.rs", ""),
        ("src/model/mod.rs", ""),
        ("src/model/friction.rs", ""),
        ("src/numerics/mod.rs", ""),
        (
            "src/query/mod.rs",
            "pub(crate) use crate::{engine::{self, Method as M}, model::{friction::{Law, G}, Design}, numerics::*};\n\
             pub use crate::model;",
        ),
    ]);
    assert_eq!(
        absolute_names(&krate, "src/query/mod.rs"),
        [
            "engine",
            "engine::Method",
            "model::friction::Law",
            "model::friction::G",
            "model::Design",
            "numerics",
            "model"
        ]
    );
}

#[test]
fn scanner_resolves_super_relative_to_the_file_and_its_inline_modules() {
    let src = "use super::super::model::Design;\n\
               fn f() { { let _ = super::Grid::new(); } }\n\
               #[cfg(test)]\nmod tests {\n    use super::*;\n    fn g() { if x { y } }\n    use super::super::Z;\n}\n\
               use self::inner::Q;";
    let krate = snippet_crate(&[
        ("src/lib.rs", ""),
        ("src/model.rs", ""),
        ("src/query/mod.rs", ""),
        ("src/query/sweep/mod.rs", ""),
        ("src/query/sweep/shard.rs", src),
    ]);
    assert_eq!(
        absolute_names(&krate, "src/query/sweep/shard.rs"),
        [
            "query::model::Design",
            "query::sweep::Grid::new",
            "query::sweep::shard",
            "query::sweep::Z",
            "query::sweep::shard::inner::Q"
        ]
    );
    // `super::super` from `query::sweep::shard` is `query`, where no `model` lives: the path stops there.
    let file = &krate.files[4];
    let deepest: Vec<String> = krate.names(file).iter().map(|n| n.file_module.join("::")).collect();
    assert_eq!(
        deepest,
        [
            "query",
            "query::sweep",
            "query::sweep::shard",
            "query::sweep",
            "query::sweep::shard"
        ]
    );
}

#[test]
fn scanner_ignores_paths_in_comments_strings_and_chars() {
    let src = "/// Doc: crate::query::A\n//! Inner doc: crate::query::B\n\
               /** crate::query::C */ /* crate::query::D /* nested crate::query::E */ crate::query::F */\n\
               // crate::query::G\n\
               fn f<'a>(s: &'a str) -> char {\n\
                   let _ = \"crate::query::H \\\" crate::query::I\";\n\
                   let _ = r#\"crate::query::J \" crate::query::K\"#;\n\
                   let _ = br##\"crate::query::L \"# crate::query::M\"##;\n\
                   let _ = b\"crate::query::N\";\n\
                   let _ = ('\"', '\\'', b'\"');\n\
                   #[doc = \"crate::query::O\"]\n\
                   let _ = crate::model::Real::new();\n\
                   'outer: loop { break 'outer; }\n\
                   'x'\n}";
    let krate = snippet_crate(&[
        ("src/lib.rs", ""),
        ("src/model.rs", ""),
        ("src/query.rs", ""),
        ("src/engine.rs", src),
    ]);
    assert_eq!(absolute_names(&krate, "src/engine.rs"), ["model::Real::new"]);
    // The line numbers survive multi-line comments and strings.
    let file = &krate.files[3];
    assert_eq!(krate.names(file)[0].line, 12);
}

#[test]
fn scanner_follows_modules_brought_in_by_use_and_child_modules() {
    let krate = snippet_crate(&[
        ("src/lib.rs", "pub mod report;\npub use report::Sink;"),
        ("src/report/mod.rs", "mod csv;\npub use csv::row;\nfn f() { csv::header(); }"),
        ("src/report/csv.rs", ""),
        ("src/query/mod.rs", "use crate::report;\nuse report::csv as c;\nfn f() { report::csv::row(); c::x(); report::Sink::new(); serde::Serialize; }"),
    ]);
    assert_eq!(absolute_names(&krate, "src/lib.rs"), ["report::Sink"]);
    assert_eq!(
        absolute_names(&krate, "src/report/mod.rs"),
        ["report::csv::row", "report::csv::header"]
    );
    let file = &krate.files[3];
    let deepest: Vec<String> = krate.names(file).iter().map(|n| n.file_module.join("::")).collect();
    assert_eq!(
        deepest,
        ["report", "report::csv", "report::csv", "report::csv", "report"]
    );
}

#[test]
fn an_item_name_stops_the_resolution() {
    let krate = snippet_crate(&[("src/lib.rs", ""), ("src/query/mod.rs", ""), ("src/query/sweep.rs", "")]);
    assert_eq!(
        krate.deepest(&module("query::sweep::Grid::new")),
        module("query::sweep")
    );
    // `Grid` is an item of `query`, so `sweep` after it is not the module `query::sweep`.
    assert_eq!(krate.deepest(&module("query::Grid::sweep")), module("query"));
    assert_eq!(krate.deepest(&module("Error")), module(""));
}

#[test]
fn the_downward_rule_fails_for_a_higher_layer_the_binary_and_the_root() {
    let krate = snippet_crate(&[
        (
            "src/lib.rs",
            "pub mod engine;\npub mod query;\nmod cli;\npub use query::margin;",
        ),
        (
            "src/engine/mod.rs",
            "use crate::model::Design; // allowed: rank 2 below rank 3\n\
             use crate::engine::exact; // allowed: its own layer\n\
             fn f() -> f64 { crate::query::margin::of(1.0) }\n\
             #[cfg(test)] mod tests { use crate::report::csv; use crate::Error; }",
        ),
        ("src/engine/exact.rs", "use super::super::query::Sweep;"),
        ("src/model.rs", "use crate::cli::Verbosity;"),
        ("src/query/mod.rs", ""),
        ("src/report/mod.rs", ""),
    ]);
    let failures = layer_violations(&krate);
    let expected = [
        "src/lib.rs:3: `cli` names the binary's `cli`",
        "src/engine/mod.rs:3: `crate::query::margin::of` names `query` (rank 6) from `engine` (rank 3)",
        "src/engine/mod.rs:4: `crate::report::csv` names `report` (rank 7) from `engine` (rank 3)",
        "src/engine/mod.rs:4: `crate::Error` names an item of the crate root",
        "src/engine/exact.rs:1: `super::super::query::Sweep` names `query` (rank 6) from `engine` (rank 3)",
        "src/model.rs:1: `crate::cli::Verbosity` names the binary's `cli`",
    ];
    assert_eq!(failures.len(), expected.len(), "{failures:#?}");
    for (failure, start) in failures.iter().zip(expected) {
        assert!(failure.starts_with(start), "{failure:?} should start with {start:?}");
    }
}

#[test]
fn the_circle_detector_finds_a_circle_and_ignores_declarations_and_self() {
    let circle = snippet_crate(&[
        ("src/lib.rs", "pub mod query;"),
        (
            "src/query/mod.rs",
            "mod advisor;\nmod sweep;\npub use sweep::Grid;\nuse self::Local;",
        ),
        (
            "src/query/sweep.rs",
            "use super::advisor::Spec;\nuse crate::query::sweep::Grid;",
        ),
        ("src/query/advisor.rs", "\nfn f() { crate::query::Report::new() }"),
    ]);
    let found = cycles(&file_graph(&circle));
    assert_eq!(found.len(), 1, "{found:#?}");
    assert!(
        found[0].contains(
            "src/query/advisor.rs:2 → src/query/mod.rs\n    src/query/mod.rs:3 → src/query/sweep.rs\n    \
             src/query/sweep.rs:1 → src/query/advisor.rs"
        ),
        "{}",
        found[0]
    );
    // Without the re-export the mod.rs only declares its children: no edge, no circle.
    let declared = snippet_crate(&[
        ("src/lib.rs", "pub mod query;"),
        ("src/query/mod.rs", "mod advisor;\nmod sweep;"),
        ("src/query/sweep.rs", "use super::advisor::Spec;"),
        ("src/query/advisor.rs", "fn f() { crate::query::Report::new() }"),
    ]);
    assert!(cycles(&file_graph(&declared)).is_empty());
}

#[test]
fn the_rank_table_check_names_unranked_files_folders_and_stale_ranks() {
    let files: Vec<String> = RANKS
        .iter()
        .map(|(name, _)| format!("src/{name}/mod.rs"))
        .chain(
            [
                "src/lib.rs",
                "src/main.rs",
                "src/cli/mod.rs",
                "src/guideline.rs",
                "src/extra/x.rs",
            ]
            .map(String::from),
        )
        .collect();
    let failures = unranked(&files, &["cli".into(), "extra".into(), "assets".into()]);
    assert_eq!(failures.len(), 3, "{failures:#?}");
    assert!(failures[0]
        .starts_with("src/guideline.rs is in module `guideline`, which has no rank: add (\"guideline\", r) to RANKS"));
    assert!(failures[1].starts_with("src/extra/x.rs is in module `extra`"));
    assert!(failures[2].starts_with("src/assets/ is a folder of no ranked module"));
    let without_io: Vec<String> = files.iter().filter(|f| !f.starts_with("src/io/")).cloned().collect();
    let stale = unranked(&without_io, &[]);
    assert!(
        stale
            .iter()
            .any(|f| f.starts_with("RANKS lists `io`, but there is no src/io.rs")),
        "{stale:#?}"
    );
}

#[test]
fn scanner_reads_dollar_crate_raw_identifiers_and_path_attributes() {
    let src = "macro_rules! run { () => { $crate::engine::run() } }\n\
               fn r#type() -> crate::model::r#loop::Design { todo!() }\n\
               let x = r#match::y;\n\
               #[path = \"other.rs\"]\nmod moved;";
    let krate = snippet_crate(&[
        ("src/lib.rs", ""),
        ("src/engine.rs", ""),
        ("src/model.rs", ""),
        ("src/model/loop.rs", ""),
        ("src/query.rs", src),
    ]);
    assert_eq!(
        absolute_names(&krate, "src/query.rs"),
        ["engine::run", "model::loop::Design"]
    );
    assert_eq!(krate.deepest(&module("model::loop::Design")), module("model::loop"));
    assert_eq!(path_attributes(src), [4]);
}
